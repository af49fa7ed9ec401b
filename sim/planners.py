"""The one registry of closed-loop planners (agents): built-in names, entry points, ``module:Name``, ``file.py:Name``.

Every entry point that takes a planner (``iaco-dwa run --planner``, ``iaco-dwa bench barn --planners``, sweep
files, a scenario's ``planner`` field, ``iaco-dwa planners``) resolves it here, with :func:`resolve_planner`:

1. a built-in name (:data:`BUILTIN`: ``iaco-dwa``, ``astar-dwa``, ``iaco-pid``, ``dwa``, ``dwa-fixed``);
2. a name another distribution declares as an entry point of the group ``iaco_dwa.planners``
   (``[project.entry-points."iaco_dwa.planners"] my-planner = "my_pkg.agent:MyAgent"``);
3. ``package.module:Name``: the attribute ``Name`` of an importable module;
4. ``path/to/file.py:Name``: the attribute ``Name`` of a Python file (relative paths from the working
   directory; in a sweep or scenario file, from that file's folder).

What is resolved is an agent class (or any callable that returns an agent when called without arguments):
an object with ``reset`` and ``act`` (``docs/agents.md``). A class may declare its parameters as a frozen
dataclass ``Params`` class attribute; the scenario overrides ``planner.FIELD`` (``--set planner.FIELD=VALUE``,
TOML ``"planner.FIELD" = VALUE``, a sweep's ``[grid]``) are checked against it (:meth:`PlannerEntry.params`)
and reach the agent in :class:`sim.agents.EpisodeStart` ``.params``.

A name that resolves to nothing raises :class:`PlannerError` (a :class:`~iaco_dwa.errors.ScenarioError`:
one line on the command line, exit code 2).
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import inspect
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from iaco_dwa.errors import ParameterError, ScenarioError
from iaco_dwa.limits import check_limits
from iaco_dwa.params import replace_checked

if TYPE_CHECKING:
    from importlib import metadata

__all__ = [
    "BUILTIN",
    "ENTRY_POINT_GROUP",
    "PlannerEntry",
    "PlannerError",
    "agent_name",
    "build_params",
    "check_planner",
    "entry_point_planners",
    "is_spec_path",
    "known_planners",
    "make_planner",
    "resolve_planner",
    "resolve_spec_path",
]

#: The entry-point group third-party distributions declare their planners in.
ENTRY_POINT_GROUP = "iaco_dwa.planners"


class PlannerError(ScenarioError):
    """A planner name or spec that resolves to no agent (unknown name, missing file or attribute, not an agent)."""


@dataclass(frozen=True)
class PlannerEntry:
    """One resolvable planner.

    Attributes:
        name: What it is called by (a built-in or entry-point name, or the spec as given).
        description: One line for ``iaco-dwa planners``.
        origin: ``built-in``, ``entry point (DIST)``, ``module`` or ``file``.
        factory: ``factory(cfg) -> agent``, ``cfg`` the episode's :class:`sim.agents.AgentConfig`.
        params_class: The agent's frozen dataclass ``Params`` (None: it declares no parameters).
    """

    name: str
    description: str
    origin: str
    factory: Callable[[Any], Any]
    params_class: type | None = None

    def params(self, overrides: Mapping[str, Any], where: str = "") -> Any:
        """The agent's ``Params`` with the ``planner.*`` ``overrides`` applied (:func:`build_params`)."""
        return build_params(self.params_class, self.name, overrides, where)

    def make(self, cfg: Any) -> Any:
        """A new agent (its ``name`` is set to :attr:`name` when it has none)."""
        agent = self.factory(cfg)
        if not callable(getattr(agent, "reset", None)) or not callable(getattr(agent, "act", None)):
            raise PlannerError(f"planner {self.name!r}: {type(agent).__name__} has no reset() and act()")
        if not getattr(agent, "name", None):
            agent.name = self.name
        return agent


def build_params(params_class: type | None, name: str, overrides: Mapping[str, Any], where: str = "") -> Any:
    """``params_class()`` with the ``planner.*`` ``overrides`` (``{field: value}``) applied; None without a class.

    Raises:
        ParameterError: for overrides of a planner without ``Params``, an unknown field or a bad value.
    """
    prefix = f"{where}: " if where else ""
    if params_class is None:
        if overrides:
            keys = ", ".join(f"planner.{k}" for k in overrides)
            raise ParameterError(f"{prefix}planner {name!r} declares no parameters (Params), got {keys}")
        return None
    try:
        base = params_class()
    except (TypeError, ValueError) as e:
        raise ParameterError(f"{prefix}planner {name!r}: Params() without arguments failed ({e})") from None
    params = replace_checked(base, dict(overrides), where)
    try:
        check_limits(params, f"planner.{name}")  # fields declared with iaco_dwa.limits.limited
    except ParameterError as e:
        raise ParameterError(f"{prefix}{e}") from None
    return params


def _idwa_agent(name: str, global_planner: str | None, cfg: Any) -> Any:
    from sim.agents.idwa import IdwaAgent

    return IdwaAgent(name, global_planner, cfg)


def _fixed_dwa_agent(name: str, global_planner: str | None, cfg: Any) -> Any:
    from sim.agents.idwa import FixedWeightDwaAgent

    return FixedWeightDwaAgent(name, global_planner, cfg)


def _follower_agent(cfg: Any) -> Any:
    from sim.agents.follower import FollowerAgent

    return FollowerAgent(cfg=cfg)


def _builtins() -> dict[str, PlannerEntry]:
    """The built-in entries; their agent modules (numpy, scipy, numba) are imported when an agent is made, so
    that the names are known cheaply (``iaco-dwa --help`` lists them)."""
    rows: list[tuple[str, str, Callable[[Any], Any]]] = [
        ("iaco-dwa", "IACO global path, IDWA through its key nodes (the paper's IACO-DWA)",
         lambda c: _idwa_agent("iaco-dwa", "iaco", c)),
        ("astar-dwa", "A* grid path reduced to key nodes, the same IDWA (a fusion like the paper's references)",
         lambda c: _idwa_agent("astar-dwa", "astar", c)),
        ("iaco-pid", "IACO global path, pure path follower with a heading PID (the paper's QBot step 3)",
         lambda c: _follower_agent(c)),
        ("dwa", "IDWA alone, aimed at the final goal (no global path)", lambda c: _idwa_agent("dwa", None, c)),
        ("dwa-fixed", "classic DWA, Table 2's Case3 weights, no Eq (10), aimed at the final goal (no global path)",
         lambda c: _fixed_dwa_agent("dwa-fixed", None, c)),
    ]  # fmt: skip
    return {n: PlannerEntry(n, d, "built-in", f) for n, d, f in rows}


#: The built-in planners by name, in the order the tables list them.
BUILTIN: dict[str, PlannerEntry] = _builtins()


def entry_point_planners() -> dict[str, metadata.EntryPoint]:
    """The planners other distributions declare in the entry-point group :data:`ENTRY_POINT_GROUP`."""
    from importlib import metadata  # here: a built-in planner needs no look-up of installed distributions

    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def known_planners() -> list[str]:
    """Built-in names, then entry-point names (sorted)."""
    return [*BUILTIN, *sorted(n for n in entry_point_planners() if n not in BUILTIN)]


def is_spec_path(spec: str) -> bool:
    """True for a ``path/to/file.py:Name`` spec."""
    target, sep, _ = spec.rpartition(":")
    return bool(sep) and target.endswith(".py")


def resolve_spec_path(spec: str, base: Path) -> str:
    """A ``file.py:Name`` spec with a relative path made absolute from ``base`` (other specs unchanged)."""
    if not is_spec_path(spec):
        return spec
    target, _, attr = spec.rpartition(":")
    p = Path(target)
    return spec if p.is_absolute() else f"{(base / p).resolve()}:{attr}"


_FILE_MODULES: dict[Path, Any] = {}


def _load_file(path_text: str, spec: str) -> Any:
    """Import the Python file once (as a module of its own, registered in ``sys.modules``)."""
    p = Path(path_text).expanduser().resolve()
    if p in _FILE_MODULES:
        return _FILE_MODULES[p]
    if not p.is_file():
        raise PlannerError(f"planner {spec!r}: no such file {path_text}")
    import hashlib

    name = f"iaco_dwa_planner_{p.stem}_{hashlib.sha256(str(p).encode()).hexdigest()[:8]}"
    mspec = importlib.util.spec_from_file_location(name, p)
    if mspec is None or mspec.loader is None:
        raise PlannerError(f"planner {spec!r}: cannot import {path_text}")
    module = importlib.util.module_from_spec(mspec)
    sys.modules[name] = module
    try:
        mspec.loader.exec_module(module)
    except Exception as e:
        del sys.modules[name]
        raise PlannerError(
            f"planner {spec!r}: importing {path_text} failed ({type(e).__name__}: {e})"
        ) from None
    _FILE_MODULES[p] = module
    return module


def _load_module(module_name: str, spec: str) -> Any:
    try:
        return importlib.import_module(module_name)
    except ImportError as e:
        raise PlannerError(f"planner {spec!r}: cannot import module {module_name!r} ({e})") from None
    except Exception as e:
        raise PlannerError(
            f"planner {spec!r}: importing {module_name} failed ({type(e).__name__}: {e})"
        ) from None


def _entry(name: str, obj: Any, origin: str) -> PlannerEntry:
    """The entry of a loaded class or factory: checks it can make agents and reads its ``Params``."""
    if not callable(obj):
        raise PlannerError(f"planner {name!r}: {obj!r} is not an agent class (it is a {type(obj).__name__})")
    if inspect.isclass(obj) and not (
        callable(getattr(obj, "reset", None)) and callable(getattr(obj, "act", None))
    ):
        raise PlannerError(f"planner {name!r}: {obj.__name__} is not an agent (it needs reset() and act())")
    params_class = getattr(obj, "Params", None)
    if params_class is not None and not (
        inspect.isclass(params_class) and dataclasses.is_dataclass(params_class)
    ):
        raise PlannerError(f"planner {name!r}: {obj.__name__}.Params must be a dataclass")
    doc = (inspect.getdoc(obj) or "").strip().splitlines()
    return PlannerEntry(name, doc[0] if doc else "", origin, lambda cfg: obj(), params_class)


def resolve_planner(spec: str) -> PlannerEntry:
    """The planner ``spec`` names (the module docstring lists the four ways).

    Raises:
        PlannerError: naming what is missing (the name, the file, the module or the attribute) or why the
            object found is not an agent.
    """
    if spec in BUILTIN:
        return BUILTIN[spec]
    eps = entry_point_planners()
    if spec in eps:
        ep = eps[spec]
        try:
            obj = ep.load()
        except Exception as e:
            raise PlannerError(f"planner {spec!r}: its entry point {ep.value!r} does not load ({type(e).__name__}: "
                               f"{e})") from None  # fmt: skip
        dist = ep.dist.name if ep.dist is not None else "?"
        return _entry(spec, obj, f"entry point ({dist})")
    target, sep, attr = spec.rpartition(":")
    if not sep or not target or not attr:
        raise PlannerError(f"unknown planner {spec!r} (known: {', '.join(known_planners())}; "
                           "or give package.module:Name or path/to/file.py:Name)")  # fmt: skip
    is_file = target.endswith(".py")
    module = _load_file(target, spec) if is_file else _load_module(target, spec)
    found: Any = module
    for part in attr.split("."):
        if not hasattr(found, part):
            raise PlannerError(f"planner {spec!r}: {target} has no attribute {attr!r}")
        found = getattr(found, part)
    return _entry(spec, found, "file" if is_file else "module")


def agent_name(agent: Any) -> str:
    """What an agent's episodes are labelled with: its ``name``, else its class's name."""
    return str(getattr(agent, "name", None) or type(agent).__name__)


def check_planner(spec: str) -> None:
    """Raise :class:`PlannerError` unless ``spec`` resolves (cheap for built-in names)."""
    if spec not in BUILTIN:
        resolve_planner(spec)


def make_planner(spec: str, cfg: Any) -> Any:
    """A new agent for ``spec`` with the episode's :class:`sim.agents.AgentConfig` ``cfg``."""
    return resolve_planner(spec).make(cfg)
