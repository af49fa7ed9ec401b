"""Every cell of every fuzzy rule table, against the tables printed in ``docs/fuzzy_rules.md``.

At a membership peak of each input exactly one term is 1 and the others 0, so exactly one rule of each table
fires with strength 1 and each output is the centroid of that rule's output term alone (1/6, 1/2 or 5/6).
Evaluating all 27 peak combinations therefore reads every cell of all five tables back out of the code, and
compares it with the document a user reads (not with the code's own tables).
"""

from __future__ import annotations

import itertools
import math
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from iaco_dwa.errors import ParameterError
from iaco_dwa.fuzzy import FuzzyWeights, MembershipSet

DOC = Path(__file__).resolve().parents[1] / "docs" / "fuzzy_rules.md"
#: Output of a single fully-fired rule, by its output term: the centroids of the three output triangles.
CENTROID = {"S": 1 / 6, "M": 1 / 2, "L": 5 / 6}
#: A peak of each input term: Gd [m], Hd [deg], Od [m] (checked below to be one-hot).
PEAKS = {
    "gd": {"S": 0.5, "M": 3.0, "L": 8.0},
    "hd": {"S": 5.0, "M": 45.0, "L": 135.0},
    "od": {"S": 0.1, "M": 0.75, "L": 2.5},
}
#: Output name -> (its controller's section and table heading in the document, row variable, column variable).
TABLES = {
    "alpha1": ("### F1", "`alpha1` (heading weight):", "gd", "hd"),
    "gamma1": ("### F1", "`gamma1` (speed weight):", "gd", "hd"),
    "beta2": ("### F2", "`beta2` (clearance weight):", "gd", "od"),
    "gamma2": ("### F2", "`gamma2` (speed weight):", "gd", "od"),
    "c": ("### F3", "`c` (share of the direction controller):", "hd", "od"),
}
OUTPUTS = ("alpha1", "gamma1", "beta2", "gamma2", "c")  # the order of FuzzyWeights.raw_outputs


def doc_tables() -> dict[str, dict[tuple[str, str], str]]:
    """Each output's table from the document: (row term, column term) -> output term."""
    text = DOC.read_text()
    out: dict[str, dict[tuple[str, str], str]] = {}
    for name, (controller, heading, _, _) in TABLES.items():
        # the first table after the heading within its controller's section (F1 and F2 both have a speed weight)
        section = text[text.index(controller) :]
        block = section[section.index(heading) :].split("\n\n")[1]
        cells: dict[tuple[str, str], str] = {}
        for line in block.splitlines():
            m = re.fullmatch(r"\| \*\*([SML])\*\* \| ([SML]) \| ([SML]) \| ([SML]) \|", line.strip())
            if m:
                for col, term in zip("SML", m.groups()[1:], strict=True):
                    cells[(m.group(1), col)] = term
        assert len(cells) == 9, f"{name}: expected a 3x3 table in {DOC.name}, found {len(cells)} cells"
        out[name] = cells
    return out


def test_peaks_are_one_hot() -> None:
    fw = FuzzyWeights()
    for var, peaks in PEAKS.items():
        for term, x in peaks.items():
            mu = fw._mu(var, x)
            assert mu == tuple(1.0 if t == term else 0.0 for t in "SML"), (var, term, mu)


def test_doc_tables_parse_and_differ() -> None:
    tables = doc_tables()
    # the parser reads distinct tables (not one table five times): the two speed weights differ
    assert tables["gamma1"] != tables["gamma2"] and tables["alpha1"] != tables["beta2"]
    assert tables["alpha1"][("M", "M")] == "M" and tables["c"][("L", "S")] == "S"


@pytest.mark.parametrize(("g", "h", "o"), list(itertools.product("SML", repeat=3)))
def test_every_rule_cell_matches_the_document(g: str, h: str, o: str) -> None:
    tables = doc_tables()
    terms = {"gd": g, "hd": h, "od": o}
    fw = FuzzyWeights()
    raw = fw.raw_outputs(PEAKS["gd"][g], math.radians(PEAKS["hd"][h]), PEAKS["od"][o])
    for name, value in zip(OUTPUTS, raw, strict=True):
        _, _, row, col = TABLES[name]
        want = tables[name][(terms[row], terms[col])]
        assert value == pytest.approx(CENTROID[want], abs=1e-9), (
            f"{name} at {row}={terms[row]}, {col}={terms[col]}"
        )


def test_the_combination_at_one_cell() -> None:
    # 3 m from the goal, facing it, obstacles far: F1 (Gd M, Hd S) alpha1 = L, gamma1 = L; F2 (Gd M, Od L)
    # beta2 = S, gamma2 = L; F3 (Hd S, Od L) c = L. alpha = c alpha1, beta = (1 - c) beta2, gamma = mix.
    out = FuzzyWeights().evaluate(3.0, 0.0, 2.5)
    c = 5 / 6
    assert out.alpha == pytest.approx(c * 5 / 6, abs=1e-9)
    assert out.beta == pytest.approx((1 - c) * 1 / 6, abs=1e-9)
    assert out.gamma == pytest.approx(c * 5 / 6 + (1 - c) * 5 / 6, abs=1e-9)


_OK_OD = ((0, 0, 0.25, 0.75), (0.25, 0.75, 1.5), (0.75, 1.5, 3, 3))


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (dict(gd_max=0.0), "gd_max must be positive"),
        (dict(hd_max=math.inf), "hd_max must be positive"),
        (dict(od_max=math.nan), "od_max must be positive"),
        (dict(gd_step=0.0), "gd_step must lie in"),
        (dict(hd_step=180.0), "hd_step must lie in"),  # a step as wide as the universe
        (dict(od_step=math.nan), "od_step must lie in"),
        (dict(out_step=1.0), r"out_step must lie in \(0, 1.0\)"),
        (dict(od_terms=_OK_OD[:2]), "od_terms needs 3 terms"),
        (dict(od_terms=(*_OK_OD, (1, 2, 3))), "od_terms needs 3 terms"),
        (dict(od_terms=((0, 0, 0.25, 0.5, 0.75), *_OK_OD[1:])), "not a sorted trimf/trapmf"),
        (dict(od_terms=((0, 0), *_OK_OD[1:])), "not a sorted trimf/trapmf"),
        (dict(od_terms=((0, 0.25, 0.1), *_OK_OD[1:])), "not a sorted trimf/trapmf"),
        (dict(od_terms=((-0.01, 0, 0.25, 0.75), *_OK_OD[1:])), "not a sorted trimf/trapmf"),
        (dict(od_terms=(*_OK_OD[:2], (0.75, 1.5, 3, 3.01))), r"inside \[0, 3.0\]"),
        (dict(out_terms=((0, 0, 0.5), (0, 0.5, 1), (0.5, 1, 1.01))), r"inside \[0, 1.0\]"),
        (
            dict(hd_terms=((0, 0, 15, 45.5), (15, 45, 90), (45, 90, 180, 180))),
            "breakpoint 45.5 is not on the 1.0 grid",
        ),
    ],
)
def test_every_membership_check_rejects_its_case(kw: dict[str, object], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        MembershipSet(**kw)  # type: ignore[arg-type]


def test_membership_checks_accept_the_edges() -> None:
    # the universe's ends themselves, a trimf beside trapmfs, a step just under the universe
    MembershipSet(od_terms=((0, 0, 0.25, 0.75), (0.25, 0.75, 3), (0.75, 1.5, 3, 3)))
    MembershipSet(gd_max=12.0, gd_step=6.0, gd_terms=((0, 0, 6), (0, 6, 12), (6, 12, 12)))


@pytest.mark.parametrize(
    "table", [("MLL", "SML"), ("MLL", "SML", "SSM", "SSM"), ("MLL", "SMLL", "SSM"), ("MLL", "SM", "SSM"),
              ("MLL", "SML", "SSX"), ("mll", "SML", "SSM")]
)  # fmt: skip
def test_every_rule_table_check_rejects_its_case(table: tuple[str, ...]) -> None:
    with pytest.raises(ParameterError, match="a rule table needs 3 rows of 3 terms"):
        FuzzyWeights(f2_gamma2=table)


def test_universes_and_curves_are_sampled_on_their_grid() -> None:
    ms = MembershipSet()
    for name, top, n in (("gd", 12.0, 241), ("hd", 180.0, 181), ("od", 3.0, 301), ("out", 1.0, 101)):
        u = ms.universe(name)
        assert (u.size, u[0], u[-1]) == (n, 0.0, top)
        assert ms.curves(name).shape == (3, n)
    gd = ms.curves("gd")
    u = ms.universe("gd")
    # S is a trapezoid (1 up to 1 m), M a triangle peaking at 3 m, L a trapezoid flat from 5 m to the end
    assert gd[0][u <= 1.0].min() == 1.0 and gd[0][u >= 3.0].max() == 0.0
    assert gd[1][np.isclose(u, 3.0)] == 1.0 and gd[1][np.isclose(u, 2.0)] == pytest.approx(0.5)
    assert gd[2][u >= 5.0].min() == 1.0 and gd[2][np.isclose(u, 4.0)] == pytest.approx(0.5)


def test_inputs_between_samples_are_interpolated_and_clamped() -> None:
    fw = FuzzyWeights()
    assert fw._mu("gd", 2.0) == pytest.approx((0.5, 0.5, 0.0))
    assert fw._mu("gd", 2.025) == pytest.approx((0.4875, 0.5125, 0.0))  # between two 0.05 m samples
    assert fw._mu("od", -1.0) == fw._mu("od", 0.0) == (1.0, 0.0, 0.0)
    assert fw._mu("od", 99.0) == fw._mu("od", 3.0) == (0.0, 0.0, 1.0)
    assert fw._mu("hd", 179.6) == pytest.approx((0.0, 0.0, 1.0))  # the last interval of the universe


def test_a_term_that_rises_to_the_universe_end_is_read_at_the_end() -> None:
    # L peaks at the top of Od (not flat there): an input at or beyond 3 m is exactly L, not one sample short
    ms = MembershipSet(od_terms=((0, 0, 0.25, 0.75), (0.25, 0.75, 1.5), (0.75, 3, 3)))
    fw = FuzzyWeights(ms)
    assert fw._mu("od", 3.0) == (0.0, 0.0, 1.0) and fw._mu("od", 7.0) == (0.0, 0.0, 1.0)
    # a kink one sample below the end: the last interval is interpolated, not extrapolated from the one before
    ms = MembershipSet(od_terms=((0, 0, 0.25, 0.75), (0.25, 0.75, 2.99), (0.75, 2.99, 3, 3)))
    assert FuzzyWeights(ms)._mu("od", 2.995) == pytest.approx((0.0, 0.0, 1.0), abs=1e-12)


def test_an_output_term_no_rule_concludes_stays_off() -> None:
    # F3 concluding L everywhere: S and M never fire, so c is L's centroid alone
    fw = FuzzyWeights(f3_c=("LLL", "LLL", "LLL"))
    for hd, od in ((0.0, 0.0), (math.radians(45), 0.75), (math.pi, 3.0)):  # at peaks: one rule fires fully
        assert fw.evaluate(4.0, hd, od).c == pytest.approx(5 / 6, abs=1e-9)


def test_evaluation_raises_no_warning() -> None:
    fw = FuzzyWeights()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fw.evaluate(3.0, 0.4, 0.6)


def test_membership_tolerances_accept_rounding() -> None:
    # a breakpoint within 1e-12 of the universe's top, and one exactly 1e-9 off the grid, are still accepted
    MembershipSet(od_terms=((0, 0, 0.25, 0.75), (0.25, 0.75, 1.5), (0.75, 1.5, 3, 3 + 1e-12)))
    MembershipSet(hd_terms=((0, 1e-9, 15, 45), (15, 45, 90), (45, 90, 180, 180)))


def test_trimf_and_trapmf_are_skfuzzys_to_the_bit() -> None:
    """The planner's own trimf/trapmf (so that running it does not import scikit-fuzzy) against skfuzzy's."""
    import skfuzzy as fuzz

    from iaco_dwa.fuzzy import trapmf, trimf

    ms = MembershipSet()
    for name in ("gd", "hd", "od", "out"):
        u = ms.universe(name)
        for t in getattr(ms, f"{name}_terms"):
            want = fuzz.trimf(u, list(t)) if len(t) == 3 else fuzz.trapmf(u, list(t))
            got = trimf(u, list(t)) if len(t) == 3 else trapmf(u, list(t))
            assert got.dtype == want.dtype and got.tobytes() == want.tobytes(), (name, t)
    rng = np.random.default_rng(3)
    for _ in range(300):
        u = np.linspace(0.0, float(rng.uniform(0.5, 20.0)), int(rng.integers(2, 400)))
        pick = rng.choice(u, 4) if rng.random() < 0.5 else rng.uniform(-1.0, u[-1] + 1.0, 4)
        t = np.sort(pick)
        assert trimf(u, t[:3]).tobytes() == fuzz.trimf(u, t[:3]).tobytes()
        assert trapmf(u, t).tobytes() == fuzz.trapmf(u, t).tobytes()
    with pytest.raises(ParameterError, match="needs a <= b <= c"):
        trimf(u, [1.0, 0.5, 2.0])


def test_running_an_episode_does_not_import_skfuzzy() -> None:
    """scikit-fuzzy is the reference the tests check against, not a module the planner loads, nor the scipy
    spatial module it pulls in (issue 17; numba itself imports ``scipy`` and, when it compiles or loads a kernel,
    ``scipy.linalg``)."""
    code = (
        "import sys; from sim.episode import run_episode; from sim.scenarios import get_scenario; "
        "r = run_episode(get_scenario('carton_room')); assert r.reached, r; "
        "print(sorted(m for m in sys.modules if m.startswith(('skfuzzy', 'scipy.spatial'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")})  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "[]"
