"""core/parallel.map_processes: pieces in spawned processes give the results, in order, that
this process gives; a failing piece raises here; the birotor study's reading families."""

from __future__ import annotations

import os

import numpy as np
import pytest

from looplab.core.parallel import ENV, default_jobs, map_processes


def _draws(seed: int, n: int) -> np.ndarray:
    # a piece whose result has every bit of a float computation: a seeded stream
    return np.random.default_rng(seed).standard_normal(n).cumsum()


def _fails(x: int) -> int:
    if x == 2:
        raise ValueError("piece 2 fails")
    return x


def test_two_processes_give_the_bits_and_order_of_one():
    pieces = [(s, 1000) for s in (5, 1, 9)]
    here = map_processes(_draws, pieces, jobs=1)
    there = map_processes(_draws, pieces, jobs=2)
    assert len(there) == 3
    for a, b in zip(here, there):
        assert a.tobytes() == b.tobytes()
    assert here[0].tobytes() == _draws(5, 1000).tobytes()


def test_a_failing_piece_raises_its_error_here():
    with pytest.raises(ValueError, match="piece 2 fails"):
        map_processes(_fails, [(1,), (2,), (3,)], jobs=2)


def test_jobs_are_checked_before_any_work(monkeypatch):
    with pytest.raises(ValueError, match="jobs=0"):
        map_processes(_draws, [(1, 2)], jobs=0)
    monkeypatch.setenv(ENV, "two")
    with pytest.raises(ValueError, match=f"{ENV}='two': allowed a whole number >= 1"):
        default_jobs()
    monkeypatch.setenv(ENV, "3")
    assert default_jobs() == 3
    monkeypatch.delenv(ENV)
    assert default_jobs() == len(os.sched_getaffinity(0))


def test_birotor_reading_families_follow_the_plant_kernel():
    # readings whose actuator reads the command's rate (the Taylor form of Eq. 17) run another
    # compiled plant; the delay and lag forms and both inverse gains share one
    from looplab.studies.birotor.readings import READINGS
    from looplab.studies.birotor.reproduce import families

    groups = families(READINGS)
    assert [sorted(g) for g in groups] == [
        ["delay/consistent", "delay/printed", "lag/consistent", "lag/printed"],
        ["taylor/consistent", "taylor/printed"],
    ]
    assert sum(len(g) for g in groups) == len(READINGS)
