"""analysis.metrics.recovery_time at the end of its window, on a signal worked by hand: the
last sample before t_end counts (the window is [t_event, t_end))."""

from __future__ import annotations

import math

import numpy as np

from looplab.analysis import metrics as M


def test_the_last_sample_before_the_window_end_counts():
    t = np.arange(10.0)
    e = np.zeros(10)
    e[8] = 5.0  # above the threshold only at 8 s
    # [2, 9): 8 s is the window's last sample and above: not recovered inside the window
    assert M.recovery_time(t, e, t_event=2.0, threshold=1.0, t_end=9.0) == math.inf
    # [2, 10): below again from 9 s
    assert M.recovery_time(t, e, t_event=2.0, threshold=1.0, t_end=10.0) == 7.0
    # [2, 8): 8 s is outside: never above
    assert M.recovery_time(t, e, t_event=2.0, threshold=1.0, t_end=8.0) == 0.0


def test_samples_before_the_event_do_not_count():
    t = np.arange(0.0, 10.0, 0.5)
    e = np.zeros_like(t)
    e[2] = 5.0  # a spike at 1 s, a second before the event
    assert M.recovery_time(t, e, t_event=2.0, threshold=1.0) == 0.0
    assert M.recovery_time(t, e, t_event=1.0, threshold=1.0) == 0.5  # its own sample counts: below from 1.5 s
    e[6] = 2.0  # and above at 3 s, after the event: below again from 3.5 s
    assert M.recovery_time(t, e, t_event=2.0, threshold=1.0) == 1.5
