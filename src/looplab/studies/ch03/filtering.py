"""The chapter's processing of the plotted signals: a 5 Hz fifth-order Butterworth low-pass
(Sect. 3 of the validation), applied forward and backward (zero phase, as post-processing)."""

from __future__ import annotations

import numpy as np

BUTTER = {"order": 5, "cutoff_hz": 5.0}


def butter(x, fs=100.0):
    from scipy.signal import butter as _b
    from scipy.signal import filtfilt

    b, a = _b(BUTTER["order"], BUTTER["cutoff_hz"], fs=fs)
    return filtfilt(b, a, np.asarray(x, dtype=float))
