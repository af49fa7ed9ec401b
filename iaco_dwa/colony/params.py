"""The parameters of the ant colony (:mod:`iaco_dwa.aco`), one switch per improvement of the paper."""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from iaco_dwa.errors import ParameterError
from iaco_dwa.limits import WHY_SIZE, check_limits, limited

WHY_EXPONENT = "an exponent of Eq (2): at 100 the choice is already greedy, and powers grow towards overflow"
WHY_RATE = "an evaporation rate (Eq 8)"
WHY_SCALE = "a pheromone scale: a million times the default changes nothing but the round-off"

__all__ = ["HAVE_NUMBA", "ACOParams"]

#: numba is installed (looked up without importing it: the walk imports it only when it compiles).
HAVE_NUMBA = importlib.util.find_spec("numba") is not None


@dataclass(frozen=True)
class ACOParams:
    """Parameters of the ant colony (defaults: the paper's, section 4.1, with every improvement on).

    Attributes:
        n_ants: Ants per iteration [-].
        n_iterations: Iterations NC_max [-].
        alpha: Pheromone exponent of Eq (2) [-].
        beta: Distance-heuristic exponent of Eq (2) [-].
        lam: Angle-factor exponent lambda of Eq (2) [-] (not given in the paper).
        rho: Constant evaporation rate [-], used when ``adaptive_rho`` is off.
        rho_min: Smallest evaporation rate of Eq (8) [-].
        rho_max: Largest evaporation rate of Eq (8) [-].
        Q: Pheromone intensity of Eqs (5)-(7) [m] (deposits are Q / L with L in metres).
        q0: Constant exploitation probability of Eq (3) [-], used when ``adaptive_q0`` is off.
        tau0: Initial pheromone [-]; ``None``: Q / L_sg (straight start-goal distance [m]).
        tau_min: Lower pheromone bound [multiples of tau0].
        tau_max: Upper pheromone bound [multiples of tau0].
        mu_min: Floor of the angle factor mu of Eq (1) [-].
        dead_end: ``"drop"``: an ant with no allowed move is dropped and counted; ``"punish"``: also set the
            pheromone of the edge that led it into the dead end to ``tau_min``; ``"backtrack"`` (a departure
            from the paper, for large maze-like maps): the ant steps back along its path and chooses again,
            the dead-end cell staying in its tabu list (:func:`iaco_dwa.colony.walk._walk_numpy`), so it is
            not lost.
        shortcut: Local search (a departure from the paper; ACO + local search as in Dorigo and Stuetzle's
            book): before the pheromone update every arrived ant's grid path is shortened by cutting out
            detours whose ends are one move apart (:func:`iaco_dwa.colony.walk._shortcut_loop`). Off in every
            paper preset.
        mu_mode: ``"x_axis"``: Eq (1) as written (:func:`angle_factor`); ``"line"``: the cosine between
            ``j -> T`` and ``S -> T`` (:func:`line_factor`).
        corner_cutting: Allow a diagonal move past an occupied orthogonal cell.
        robot_radius: Clearance kept by the path optimisation [m] (QBot 2e: 0.35 m diameter / 2).
        angle_heuristic: Use mu (Eqs 1-2).
        adaptive_q0: Use the pseudo-random transition of Eqs (3)-(4).
        reward_punish: Use the reward/punishment update of Eqs (5)-(7).
        adaptive_rho: Use the evaporation schedule of Eq (8).
        optimise_path: Apply the key-node path optimisation (section 3.1.3).
        elitist: Reward the best-so-far path in Eq (6) (else the iteration's best).
        smoothing: Path optimisation method, see :func:`iaco_dwa.smoothing.optimise_path`.
        candidates: How many of the run's shortest distinct iteration-best grid paths are optimised; the
            shortest optimised one is returned [-].
        backend: Ant-walk back-end: ``"auto"`` (numba if installed), ``"numba"`` or ``"numpy"``.
    """

    n_ants: int = limited(
        50, 1, 10_000, "-", "200x the paper's 50; the colony's memory grows with it (work limits)"
    )
    n_iterations: int = limited(100, 1, 10_000, "-", "100x the paper's 100 (see the work limits)")
    alpha: float = limited(1.0, 0, 100, "-", WHY_EXPONENT)
    beta: float = limited(7.0, 0, 100, "-", WHY_EXPONENT)
    lam: float = limited(1.0, 0, 100, "-", WHY_EXPONENT)
    rho: float = limited(0.3, 0, 1, "-", WHY_RATE, open_lo=True, open_hi=True)
    rho_min: float = limited(0.2, 0, 1, "-", WHY_RATE, open_lo=True, open_hi=True)
    rho_max: float = limited(0.5, 0, 1, "-", WHY_RATE, open_lo=True, open_hi=True)
    Q: float = limited(1.0, 0, 1e6, "m", WHY_SCALE, open_lo=True)
    q0: float = limited(0.0, 0, 1, "-", "a probability")
    tau0: float | None = limited(None, 0, 1e6, "-", WHY_SCALE, open_lo=True)
    tau_min: float = limited(0.05, 0, 1, "x tau0", "a floor at most the initial pheromone", open_lo=True)
    tau_max: float = limited(20.0, 1, 1e6, "x tau0", WHY_SCALE)
    mu_min: float = limited(0.05, 0, 1, "-", "a floor of the angle factor, itself in [0, 1]", open_lo=True)
    dead_end: str = "drop"
    shortcut: bool = False
    mu_mode: str = "x_axis"
    corner_cutting: bool = False
    robot_radius: float = limited(0.175, 0, 5, "m", WHY_SIZE)
    angle_heuristic: bool = True
    adaptive_q0: bool = True
    reward_punish: bool = True
    adaptive_rho: bool = True
    optimise_path: bool = True
    elitist: bool = True
    smoothing: str = "greedy"
    candidates: int = limited(1, 1, 1000, "-", "each candidate is key-node optimised: 1000 is minutes")
    backend: str = "auto"

    def __post_init__(self) -> None:
        for name in ("n_ants", "n_iterations", "candidates"):
            v = getattr(self, name)
            if not isinstance(v, int | np.integer) or isinstance(v, bool) or v < 1:
                raise ParameterError(f"ACOParams.{name} must be a whole number >= 1, got {v!r}")
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                raise ParameterError(f"ACOParams.{f.name} must be finite, got {v!r}")
        for name in ("alpha", "beta", "lam"):
            if getattr(self, name) < 0:
                raise ParameterError(f"ACOParams.{name} must be >= 0, got {getattr(self, name)!r}")
        for name in ("rho", "rho_min", "rho_max"):
            v = getattr(self, name)
            if not 0.0 < v < 1.0:
                raise ParameterError(f"ACOParams.{name} must lie in (0, 1), got {v!r}")
        if self.rho_min > self.rho_max:
            raise ParameterError(f"ACOParams.rho_min ({self.rho_min}) exceeds rho_max ({self.rho_max})")
        if self.Q <= 0:
            raise ParameterError(f"ACOParams.Q must be > 0, got {self.Q!r}")
        if not 0.0 <= self.q0 <= 1.0:
            raise ParameterError(f"ACOParams.q0 must lie in [0, 1], got {self.q0!r}")
        if self.tau0 is not None and not (math.isfinite(self.tau0) and self.tau0 > 0):
            raise ParameterError(f"ACOParams.tau0 must be > 0 (or None), got {self.tau0!r}")
        if not 0.0 < self.tau_min <= 1.0 <= self.tau_max:
            raise ParameterError(
                f"ACOParams needs 0 < tau_min <= 1 <= tau_max (multiples of tau0), got {self.tau_min}, {self.tau_max}"
            )
        if not 0.0 < self.mu_min <= 1.0:
            raise ParameterError(f"ACOParams.mu_min must lie in (0, 1], got {self.mu_min!r}")
        if self.robot_radius < 0:
            raise ParameterError(f"ACOParams.robot_radius must be >= 0 m, got {self.robot_radius!r}")
        from iaco_dwa.smoothing import METHODS

        if self.smoothing not in METHODS:
            raise ParameterError(
                f"ACOParams.smoothing must be one of {', '.join(METHODS)}, got {self.smoothing!r}"
            )
        if self.mu_mode not in ("x_axis", "line"):
            raise ParameterError(f"ACOParams.mu_mode must be x_axis or line, got {self.mu_mode!r}")
        if self.dead_end not in ("drop", "punish", "backtrack"):
            raise ParameterError(
                f"ACOParams.dead_end must be drop, punish or backtrack, got {self.dead_end!r}"
            )
        if self.backend not in ("auto", "numba", "numpy"):
            raise ParameterError(f"ACOParams.backend must be auto, numba or numpy, got {self.backend!r}")
        if self.backend == "numba" and not HAVE_NUMBA:
            raise ParameterError("ACOParams.backend='numba' but numba is not installed")
        check_limits(self)

    @classmethod
    def iaco(cls, **overrides: Any) -> ACOParams:
        """IACO: every improvement on (Table 1, row "IACO")."""
        return cls(**overrides)

    @classmethod
    def simulation1(cls, **overrides: Any) -> ACOParams:
        """Table 1's "Simulation 1": every improvement but the path optimisation."""
        return replace(cls(optimise_path=False), **overrides)

    @classmethod
    def classic(cls, **overrides: Any) -> ACOParams:
        """The classic ACO (Ant System with roulette choice, constant rho, eta = 1/d only)."""
        base = cls(
            angle_heuristic=False,
            adaptive_q0=False,
            reward_punish=False,
            adaptive_rho=False,
            optimise_path=False,
            q0=0.0,
        )
        return replace(base, **overrides)
