"""Scale-out: a sweep on a two-node Ray cluster (``ray.cluster_utils.Cluster``) records the same ledger rows
as the local process pool (issue 17; the README's recipe "Sweeps and benchmarks on a Ray cluster")."""

from __future__ import annotations

from pathlib import Path

import pytest

from experiments.ledger import Ledger
from experiments.sweep import load_sweep, run_sweep


def _config(tmp_path: Path) -> Path:
    f = tmp_path / "cluster.toml"
    f.write_text(
        'name = "cluster"\nscenarios = ["carton_room"]\nplanners = ["iaco-dwa", "dwa"]\nseeds = 2\ntime_limit = 2.0\n'
    )
    return f


def _keys(ledger: Path) -> list[tuple[object, ...]]:
    with Ledger(ledger) as led:
        return [r.key() for r in led.rows()]


@pytest.mark.slow  # about 20 s on 2 cores (a cluster of two Ray nodes starts), so it stays in make test
def test_two_node_ray_cluster_gives_the_pool_rows(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    pytest.importorskip("ray", reason="Ray is not installed (pip install -e '.[test,ray]')")
    import ray
    from ray.cluster_utils import Cluster

    monkeypatch.delenv("RAY_ADDRESS", raising=False)  # ray.init sets it: restored after the test
    cfg = load_sweep(_config(tmp_path))
    pool = run_sweep(cfg, tmp_path / "pool.sqlite", workers=2)
    cluster = Cluster(
        initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False}
    )  # the head: one CPU
    try:
        cluster.add_node(num_cpus=1)  # a second node, one CPU: two actors of one CPU each need both nodes
        cluster.wait_for_nodes()
        ray.init(address=cluster.address, log_to_driver=False)
        assert len([n for n in ray.nodes() if n["Alive"]]) == 2
        s = run_sweep(cfg, tmp_path / "ray.sqlite", workers=2, ray_address=cluster.address)
    finally:
        ray.shutdown()
        cluster.shutdown()
    assert (pool.done, pool.failed, s.done, s.failed) == (4, 0, 4, 0)
    rows = _keys(tmp_path / "ray.sqlite")
    assert len(rows) == 4 and all(r[6] == "done" for r in rows)
    assert rows == _keys(tmp_path / "pool.sqlite")
