"""Mutation testing of the modules that hold the rules (``make mutate``): mutmut, one group per module.

Each group mutates its own files (optionally only the functions matching name patterns) and runs only the
fast unit tests of that module, so a run is practical on 2 cores. Every group runs in its own folder under
``runs/mutation/<group>`` (mutmut reads its configuration from the ``pyproject.toml`` of the folder it runs in:
each group writes its own). The report, ``docs/mutation.md``, lists per group the mutants, how many the tests
killed, the survivors that are explained as equivalent (``docs/mutation_equivalent.toml``: mutant name ->
why no test can tell it from the original) and the survivors that are not, and the run time.

Score = (killed + timeout) / (mutants - equivalent); a mutant with no test that reaches it counts as surviving.

The named mutants of issue 18 (one operator each, applied by hand to a copy of the tree) are checked by
:func:`named_mutants`: each must make its own module's tests fail.

Usage: ``python -m experiments.mutation [GROUP ...] [--workers N] [--named-only] [--report PATH]``
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / "runs" / "mutation"
EQUIVALENT = ROOT / "docs" / "mutation_equivalent.toml"
REPORT = ROOT / "docs" / "mutation.md"


@dataclass(frozen=True)
class Group:
    """One module (or a few files of one package) and the unit tests that check it.

    Attributes:
        name: Group name (a folder under ``runs/mutation``).
        files: Files to mutate, relative to the project root.
        tests: pytest arguments that select its tests (files, ``-k`` expressions).
        only: mutmut mutant-name patterns to run (empty: every mutant of ``files``).
        skip: mutant-name patterns left out of the score (see ``note``).
        note: What is left out and why (printed in the report).
    """

    name: str
    files: tuple[str, ...]
    tests: tuple[str, ...]
    only: tuple[str, ...] = ()
    skip: tuple[str, ...] = ()
    note: str = ""


GROUPS: tuple[Group, ...] = (
    Group("barn", ("experiments/bench/barn.py",), ("tests/test_rules_barn.py", "tests/test_bench_barn.py"),
          only=("experiments.bench.barn.x_barn_score*", "experiments.bench.barn.x__job*",
                "experiments.bench.barn.x_summarise*", "experiments.bench.barn.x_reference_length*"),
          note="the scoring: barn_score, the success gate of _job, summarise, reference_length; not the "
               "report writers"),
    Group("rooms", ("experiments/bench/rooms.py",), ("tests/test_rules_rooms.py",),
          only=("experiments.bench.rooms.x__job*", "experiments.bench.rooms.x_summarise*"),
          note="the success gate of _job and summarise; not the report writers"),
    Group("ledger", ("experiments/ledger.py",), ("tests/test_rules_sweep.py", "tests/test_rules_ledger.py",
                                                 "tests/test_sweep.py", "-k", "not ray and not killed and not pool")),
    Group("fuzzy", ("iaco_dwa/fuzzy.py",), ("tests/test_fuzzy.py", "tests/test_rules_fuzzy.py",
                                            "-k", "not skfuzzy_control"),
          skip=("iaco_dwa.fuzzy.x_build_skfuzzy_controllers*",),
          note="build_skfuzzy_controllers is left out: it builds scikit-fuzzy's own controllers, the reference "
               "that test_numpy_path_equals_skfuzzy_control checks the rules against (that test takes ~20 s "
               "a run, too long to run once per mutant)"),
    Group("episode", ("sim/task.py",), ("tests/test_rules_stuck.py",
                                        "tests/test_episode.py::test_blind_robot_collides_and_stops_at_once",
                                        "tests/test_episode.py::test_timeout_ends_the_episode_at_the_limit",
                                        "tests/test_episode.py::test_a_contact_shorter_than_a_control_tick_is_a_collision"),
          only=("sim.task.xǁNavigationTaskǁ_check_stuck*", "sim.task.xǁNavigationTaskǁafter_step*",
                "sim.task.xǁEpisodeOptionsǁ__post_init__*"),
          note="the outcome rules of sim/task.py only: NavigationTask.after_step and _check_stuck, "
               "EpisodeOptions' checks"),
    Group("control", ("sim/control.py",), ("tests/test_control.py", "tests/test_rules_control.py")),
    Group("colony", ("iaco_dwa/colony/equations.py", "iaco_dwa/colony/run.py", "iaco_dwa/colony/params.py"),
          ("tests/test_aco.py", "tests/test_rules_colony.py", "tests/test_rules_equations.py", "tests/test_rules_colony_run.py",
           "-k", "not numba_backends_agree and not never_beat_the_optima and not dungeon"),
          note="walk.py (the ant walk) is left out: its loops are compiled by numba, which cannot compile "
               "mutmut's trampolines"),
    Group("hybrid", ("iaco_dwa/hybrid.py",), ("tests/test_hybrid.py", "tests/test_rules_hybrid.py")),
    Group("dwa", ("iaco_dwa/dwa/critics.py", "iaco_dwa/dwa/checks.py", "iaco_dwa/dwa/generators.py",
                  "iaco_dwa/dwa/planner.py"),
          ("tests/test_dwa.py", "tests/test_dwa_parts.py", "tests/test_moving_dwa.py", "tests/test_rules_dwa.py",
           "-k", "not arc_distance_equals_finely")),
)  # fmt: skip

_KILLED = {1, 3, -11}  # -11: the test process died of SIGSEGV on the mutant (mutmut: "segfault"): detected
_TIMEOUT = {-24, 24, 152, 255, 36}
_SURVIVED = {0, 5, 33}  # 5, 33: no test reaches the mutant


def _write_config(folder: Path, g: Group) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("iaco_dwa", "sim", "experiments", "tests", "docs", "models"):
        link = folder / name
        if not link.exists():
            link.symlink_to(ROOT / name)
    lines = [
        "[tool.mutmut]",
        'source_paths = ["iaco_dwa", "sim", "experiments"]',
        f"only_mutate = {json.dumps(list(g.files))}",
        'also_copy = ["docs", "models"]',
        f"pytest_add_cli_args_test_selection = {json.dumps(list(g.tests), ensure_ascii=False)}",
        'pytest_add_cli_args = ["-p", "no:cacheprovider", "-p", "no:xdist", "-q"]',
        "use_git_change_detection = false",
    ]
    (folder / "pyproject.toml").write_text("\n".join(lines) + "\n", encoding="utf-8")


def _exit_codes(folder: Path, g: Group) -> dict[str, int | None]:
    """Mutant name -> mutmut's exit code, from the ``.meta`` files of the group's folder."""
    import fnmatch

    out: dict[str, int | None] = {}
    for f in g.files:
        meta = folder / "mutants" / (f + ".meta")
        if not meta.exists():
            continue
        for k, v in json.loads(meta.read_text()).get("exit_code_by_key", {}).items():
            if (not g.only or any(fnmatch.fnmatch(k, p) for p in g.only)) and not any(
                fnmatch.fnmatch(k, p) for p in g.skip
            ):
                out[k] = v
    return out


def _diffs(folder: Path, g: Group, names: list[str]) -> dict[str, str]:
    """The changed lines of each mutant: its function against ``__mutmut_orig`` in mutmut's mutated files
    (what ``mutmut show`` prints, without starting mutmut once per mutant)."""
    import ast
    import difflib

    funcs: dict[str, str] = {}
    for f in g.files:
        path = folder / "mutants" / f
        if not path.exists():
            continue
        text = path.read_text()
        src = text.splitlines()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef) and "__mutmut_" in node.name:
                funcs[node.name] = "\n".join(src[node.lineno - 1 : node.end_lineno])
    out = {}
    for k in names:
        local = k.rsplit(".", 1)[-1] if "ǁ" not in k else k[k.index("xǁ") :]
        orig = funcs.get(local.rsplit("__mutmut_", 1)[0] + "__mutmut_orig", "")
        new = funcs.get(local, "")
        if not orig or not new:
            out[k] = ""
            continue
        a_lines = orig.splitlines()[1:]  # the def line differs by name only
        b_lines = new.splitlines()[1:]
        out[k] = "\n".join(ln for ln in difflib.unified_diff(a_lines, b_lines, lineterm="", n=0)
                           if ln[:1] in "+-" and not ln.startswith(("+++", "---")))  # fmt: skip
    return out


def _merge_results(r: dict[str, object]) -> None:
    """Keep the latest result of each group in ``runs/mutation/results.json`` (groups may be run apart)."""
    f = WORK / "results.json"
    old = json.loads(f.read_text()) if f.exists() else []
    merged = {str(x["group"]): x for x in old}
    merged[str(r["group"])] = r
    order = [g.name for g in GROUPS]
    f.write_text(json.dumps(sorted(merged.values(), key=lambda x: order.index(str(x["group"]))), indent=1))


def collect_group(g: Group, wall: float, returncode: int) -> dict[str, object]:
    """Counts, survivors (with diffs) and wall time of a finished group run."""
    folder = WORK / g.name
    codes = _exit_codes(folder, g)
    survivors = sorted(k for k, v in codes.items() if v in _SURVIVED or v not in _KILLED | _TIMEOUT)
    no_tests = sorted(k for k, v in codes.items() if v in (5, 33))
    return {
        "group": g.name,
        "returncode": returncode,
        "mutants": len(codes),
        "killed": sum(v in _KILLED for v in codes.values()),
        "timeout": sum(v in _TIMEOUT for v in codes.values()),
        "no_tests": len(no_tests),
        "no_tests_names": no_tests,
        "survivors": survivors,
        "diffs": _diffs(folder, g, [k for k in survivors if k not in no_tests]),
        "wall_s": wall,
    }


def run_group(g: Group, workers: int) -> dict[str, object]:
    """Run mutmut for one group (afresh) and collect its result."""
    folder = WORK / g.name
    if (folder / "mutants").exists():
        shutil.rmtree(folder / "mutants")  # a fresh run: never reuse verdicts of older code
    _write_config(folder, g)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["MUJOCO_GL"] = os.environ.get("MUJOCO_GL", "egl")
    env["HYPOTHESIS_PROFILE"] = "ci"
    mutmut = str(Path(sys.executable).with_name("mutmut"))
    t0 = time.perf_counter()
    with (folder / "mutmut.log").open("w") as log:
        proc = subprocess.run([mutmut, "run", "--max-children", str(workers), *g.only], cwd=folder, env=env,
                              stdout=log, stderr=subprocess.STDOUT)  # fmt: skip
    wall = time.perf_counter() - t0
    (folder / "wall_s.txt").write_text(f"{wall:.1f}\n")
    return collect_group(g, wall, proc.returncode)


# -- the named mutants of issue 18, applied by hand --------------------------------------------------------

NAMED: tuple[tuple[str, str, str, str, tuple[str, ...]], ...] = (
    ("BARN success gate: first `and` -> `or`", "experiments/bench/barn.py",
     'ok = r.outcome == "reached" and r.collisions == 0',
     'ok = r.outcome == "reached" or r.collisions == 0',
     ("tests/test_rules_barn.py", "tests/test_bench_barn.py")),
    ("fuzzy F1 alpha1 cell (Gd M, Hd S) LMS -> SMS", "iaco_dwa/fuzzy.py",
     'F1_ALPHA1: tuple[str, ...] = ("LLM", "LMS", "MSS")',
     'F1_ALPHA1: tuple[str, ...] = ("LLM", "SMS", "MSS")',
     ("tests/test_fuzzy.py", "tests/test_rules_fuzzy.py")),
    ("sweep retry: `status != 'done'` -> `= 'done'`", "experiments/ledger.py",
     "WHERE episodes.status != 'done'", "WHERE episodes.status = 'done'",
     ("tests/test_rules_sweep.py", "tests/test_sweep.py")),
    ("box merger: fewer rectangles `<` -> `>`", "sim/scene.py",
     "return by_cols if len(by_cols) < len(by_rows) else by_rows",
     "return by_cols if len(by_cols) > len(by_rows) else by_rows",
     ("tests/test_scene.py", "tests/test_rules_scene.py")),
)  # fmt: skip


def named_mutants() -> list[dict[str, object]]:
    """Apply each named mutant to a copy of the tree and run that module's tests: each must fail."""
    out = []
    for title, path, old, new, tests in NAMED:
        copy = WORK / "named"
        if copy.exists():
            shutil.rmtree(copy)
        for name in ("iaco_dwa", "sim", "experiments", "tests", "docs", "models"):
            shutil.copytree(ROOT / name, copy / name, ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copy2(ROOT / "pyproject.toml", copy / "pyproject.toml")
        src = (copy / path).read_text()
        assert src.count(old) == 1, f"{path}: the text to mutate is not there once: {old!r}"
        (copy / path).write_text(src.replace(old, new))
        env = {**os.environ, "PYTHONPATH": str(copy), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *tests]
        t0 = time.perf_counter()
        r = subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True)
        tail = [
            ln
            for ln in r.stdout.splitlines()
            if ln.startswith("FAILED") or (" passed" in ln and " in " in ln)
        ]
        out.append({"title": title, "file": path, "old": old, "new": new, "command": " ".join(["pytest", *tests]),
                    "returncode": r.returncode, "killed": r.returncode == 1, "summary": tail,
                    "wall_s": time.perf_counter() - t0})  # fmt: skip
        shutil.rmtree(copy)
    return out


# -- report ------------------------------------------------------------------------------------------------


def _equivalent() -> dict[str, str]:
    if not EQUIVALENT.exists():
        return {}
    return {k: str(v) for k, v in tomllib.loads(EQUIVALENT.read_text()).items()}


def write_report(
    results: list[dict[str, object]], named: list[dict[str, object]], path: Path, note: str = ""
) -> str:
    eq = _equivalent()
    lines = [
        "# Mutation testing (generated by `make mutate`; do not edit)",
        "",
        "mutmut 3.8 over the modules that hold the rules, each group with only its own fast unit tests",
        "(`experiments/mutation.py`: `GROUPS`). Score = (killed + timeout) / (mutants - equivalent); a mutant",
        "no selected test reaches counts as surviving; one that crashes the test process (SIGSEGV, e.g. a None",
        "name handed to MuJoCo) counts as killed. Equivalent mutants and why: `docs/mutation_equivalent.toml`.",
        "",
        "| group | files | mutants | killed | timeout | equivalent | surviving (of which no test reaches) | score "
        "| run time [s] |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    by = {str(g.name): g for g in GROUPS}
    for r in results:
        surv = [str(s) for s in r["survivors"]]  # type: ignore[attr-defined]
        n_eq = sum(s in eq for s in surv)
        real = len(surv) - n_eq
        denom = int(r["mutants"]) - n_eq  # type: ignore[call-overload]
        score = (int(r["killed"]) + int(r["timeout"])) / denom if denom else float("nan")  # type: ignore[call-overload]
        files = ", ".join(f"`{f}`" for f in by[str(r["group"])].files)
        lines.append(f"| {r['group']} | {files} | {r['mutants']} | {r['killed']} | {r['timeout']} | {n_eq} | "
                     f"{real} ({r.get('no_tests', 0)}) | {100 * score:.1f} % | {float(r['wall_s']):.0f} |")  # type: ignore[arg-type]  # fmt: skip
    lines.append("")
    missing = [g.name for g in GROUPS if not any(r["group"] == g.name for r in results)]
    if missing:
        lines += [f"Not measured in this run: {', '.join(missing)}.", ""]
    if note:
        lines += [note, ""]
    for g in GROUPS:
        if g.note and any(r["group"] == g.name for r in results):
            lines.append(f"- {g.name}: {g.note}.")
    lines += ["", "## Surviving mutants", ""]
    for r in results:
        surv = [str(s) for s in r["survivors"]]  # type: ignore[attr-defined]
        if not surv:
            continue
        lines.append(f"### {r['group']}")
        lines.append("")
        unreached = set(r.get("no_tests_names", []))  # type: ignore[call-overload]
        if unreached:
            by_fn: dict[str, int] = {}
            for s in sorted(unreached):
                fn = s.rsplit("__mutmut_", 1)[0]
                by_fn[fn] = by_fn.get(fn, 0) + 1
            for fn, n in by_fn.items():
                lines.append(f"- `{fn}`: {n} mutants that no selected test reaches")
        for s in surv:
            if s in unreached:
                continue
            why = eq.get(s)
            lines.append(f"- `{s}`: " + (f"equivalent: {why}" if why else "**not killed, not explained**"))
            diff = str(r["diffs"].get(s, "")).strip()  # type: ignore[attr-defined]
            if diff:
                body = "\n".join(ln for ln in diff.splitlines() if ln.startswith(("+", "-")) and
                                 not ln.startswith(("+++", "---")))  # fmt: skip
                lines += ["", "  ```diff", *("  " + ln for ln in body.splitlines()), "  ```"]
        lines.append("")
    if named:
        lines += ["## The named mutants of issue 18, applied by hand", "",
                  "Each mutation is applied to a copy of the tree and only its own module's tests are run.", "",
                  "| mutant | file | tests run | result |", "|---|---|---|---|"]  # fmt: skip
        for nm in named:
            res = "; ".join(str(x) for x in nm["summary"] if str(x).startswith("FAILED") or " in " in str(x))  # type: ignore[attr-defined]
            verdict = "killed" if nm["killed"] else "**survived**"
            lines.append(f"| {nm['title']} | `{nm['file']}` | `{nm['command']}` | {verdict}: {res} |")
        lines.append("")
    text = "\n".join(lines)
    path.write_text(text)
    return text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.mutation", description=__doc__.splitlines()[0])
    ap.add_argument(
        "groups", nargs="*", help=f"groups to run (default: all of {', '.join(g.name for g in GROUPS)})"
    )
    ap.add_argument("--workers", type=int, default=2, help="mutants tested at once (default 2)")
    ap.add_argument("--named-only", action="store_true", help="only the hand-applied named mutants")
    ap.add_argument("--no-named", action="store_true", help="skip the hand-applied named mutants")
    ap.add_argument("--collect-only", action="store_true",
                    help="collect the groups' finished runs from runs/mutation/<group> without running them")  # fmt: skip
    ap.add_argument("--note", default="", help="a paragraph added to the report (what this run left out)")
    ap.add_argument("--report-only", action="store_true",
                    help="write the report from the last run's runs/mutation/results.json")  # fmt: skip
    ap.add_argument(
        "--report", type=Path, default=REPORT, help=f"report file (default {REPORT.relative_to(ROOT)})"
    )
    a = ap.parse_args(argv)
    names = {g.name for g in GROUPS}
    unknown = [n for n in a.groups if n not in names]
    if unknown:
        print(f"mutation: error: unknown group(s) {', '.join(unknown)} (known: {', '.join(sorted(names))})",
              file=sys.stderr)  # fmt: skip
        return 2
    chosen = [g for g in GROUPS if not a.groups or g.name in a.groups]
    results: list[dict[str, object]] = []
    t0 = time.perf_counter()
    if a.report_only:
        results = json.loads((WORK / "results.json").read_text())
        named = json.loads((WORK / "named.json").read_text()) if (WORK / "named.json").exists() else []
        write_report(results, named, a.report, a.note)
        print(f"report: {a.report}")
        return 0
    if not a.named_only:
        for g in chosen:
            print(f"=== mutation {g.name}", flush=True)
            if a.collect_only:
                wall_file = WORK / g.name / "wall_s.txt"
                r = collect_group(g, float(wall_file.read_text()) if wall_file.exists() else float("nan"), 0)
            else:
                r = run_group(g, a.workers)
            results.append(r)
            _merge_results(r)
            print(f"    {r['mutants']} mutants, {r['killed']} killed, {r['timeout']} timeout, "
                  f"{len(r['survivors'])} surviving, {float(r['wall_s']):.0f} s", flush=True)  # type: ignore[arg-type]  # fmt: skip
    named = [] if a.no_named else named_mutants()
    if named:
        (WORK / "named.json").write_text(json.dumps(named, indent=1))
    for n in named:
        print(f"named: {n['title']}: {'killed' if n['killed'] else 'SURVIVED'}", flush=True)
    write_report(results, named, a.report, a.note)
    print(f"report: {a.report} ({time.perf_counter() - t0:.0f} s)")
    return 0 if all(n["killed"] for n in named) else 1


if __name__ == "__main__":
    sys.exit(main())
