"""Benchmark loaders against the data's own stated facts."""

from __future__ import annotations

import pytest

from iaco_dwa.benchmarks import benchmarks_dir, load_barn, load_movingai, load_scen
from iaco_dwa.errors import ScenarioError


def test_barn_worlds_match_readme_facts(benchmarks) -> None:
    worlds = load_barn(benchmarks / "barn")
    assert len(worlds) == 50
    assert [w.id for w in worlds] == list(range(0, 300, 6))
    for w in worlds:
        assert w.grid.shape == (90, 30)
        assert w.start_cell == (69, 15) and w.goal_cell == (3, 15)
        # the README's rule: col = floor((x - ox)/res), row = H - 1 - floor((y - oy)/res)
        assert tuple(w.grid.world_to_cell(w.start_xy)) == w.start_cell
        assert tuple(w.grid.world_to_cell(w.goal_xy)) == w.goal_cell
        assert not w.grid.occupancy[w.reference_path[:, 0], w.reference_path[:, 1]].any()
        assert w.grid.occupancy[26:56, 0].all() and w.grid.occupancy[26:56, 29].all()


def test_movingai_sets_load(benchmarks) -> None:
    sets = load_movingai(benchmarks / "movingai")
    assert len(sets) == 6
    assert sum(len(p) for _, p in sets) == 16 + 20 + 20 + 20 + 19 + 20
    for _grid, problems in sets:
        for pr in problems:
            assert pr.bucket == int(pr.optimal_length // 4)


def test_bad_scen_and_missing_folder(tmp_path) -> None:
    f = tmp_path / "x.scen"
    f.write_text("version 1\n0\ta.map\t4\t4\t0\t0\t1\n")
    with pytest.raises(ScenarioError, match="line 2: expected 9 fields"):
        load_scen(f)
    with pytest.raises(ScenarioError, match="benchmark folder not found"):
        benchmarks_dir(tmp_path / "nope")
