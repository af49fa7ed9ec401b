"""experiments/fingerprint.py: the behaviour fingerprint used to check that a refactor changes nothing."""

from __future__ import annotations


def test_the_fingerprint_lists_its_episodes_and_hashes_one() -> None:
    from experiments.fingerprint import fingerprint_jobs, fingerprint_line

    assert (len(fingerprint_jobs()), len(fingerprint_jobs(quick=True))) == (85, 53)
    line = fingerprint_line(("scn", "u_trap", "iaco-dwa", 0))
    assert line == fingerprint_line(("scn", "u_trap", "iaco-dwa", 0))  # deterministic
    assert line.split()[:4] == ["scn", "u_trap", "iaco-dwa", "0"] and len(line.split()[-1]) == 16
