"""signals/reference.py's paper constants against the seed text (seed 0, the birotor CTC paper,
Sec. 3): "the desired angular position was changed according to a predefined time schedule
(0 degrees for 15 s, than +40, -40, +20, -20, +30, -30 and 0 degrees for 10-10 s) ... four
first-order serially connected low-pass filters with time constants of 0.2 s"; the runs "lasting
for 85 s"; the chirp "from 0.001 Hz to 0.57 Hz ... -30 minimal and +30 maximal values"."""

from __future__ import annotations

import numpy as np

from looplab.signals.reference import N_LAGS, PAPER_DURATION, PAPER_SCHEDULE, SMOOTHER_T, Chirp, schedule

# typed from the sentence above: 0 deg for 15 s, then each level for 10 s
LEVELS = [0.0, 40.0, -40.0, 20.0, -20.0, 30.0, -30.0, 0.0]
STARTS = [0.0] + [15.0 + 10.0 * k for k in range(7)]


def test_the_schedule_is_the_papers():
    assert [s for s, _ in PAPER_SCHEDULE] == STARTS
    assert [v for _, v in PAPER_SCHEDULE] == LEVELS
    assert STARTS[-1] + 10.0 == PAPER_DURATION == 85.0


def test_the_schedule_read_at_the_middle_of_each_hold():
    mid = [7.5] + [s + 5.0 for s in STARTS[1:]]
    np.testing.assert_array_equal(schedule(mid), LEVELS)
    # and just before each change the previous level holds
    np.testing.assert_array_equal(schedule([s - 1e-6 for s in STARTS[1:]]), LEVELS[:-1])


def test_the_smoother_and_chirp_constants():
    assert (N_LAGS, SMOOTHER_T) == (4, 0.2)
    c = Chirp()
    assert (c.f0, c.f1, c.amplitude) == (0.001, 0.57, 30.0)
