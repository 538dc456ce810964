"""signals/reference.py beyond the flagship's defaults: the smoother's step at any offset of its
state vector against Phi x + Gam r (numpy's matmul), the chirp's rate after its sweep against
the derivative of its phase written by hand, and the smoother's disk-cache key (the switch that
turns it off and the versions it must hold, as its docstring says)."""

import dataclasses
import math

import numpy as np
import pytest

import looplab.signals.reference as ref


@pytest.mark.parametrize("o", [0, 1, 3, 5])
def test_the_smoother_step_is_phi_x_plus_gam_r_at_any_offset(o):
    rng = np.random.default_rng(7)
    mo = 3
    m = rng.normal(size=mo + 20)
    phi, gam = m[mo : mo + 16].reshape(4, 4), m[mo + 16 : mo + 20]
    s = rng.normal(size=o + 6)
    x = s[o : o + 4].copy()
    rest = np.delete(s, range(o, o + 4)).copy()
    ref.smoother_step(s, o, 0.7, m, mo)
    np.testing.assert_allclose(s[o : o + 4], phi @ x + gam * 0.7, rtol=1e-13, atol=1e-14)
    np.testing.assert_array_equal(np.delete(s, range(o, o + 4)), rest)  # nothing else written


def test_the_chirp_after_its_sweep_turns_at_f1():
    f0, f1, D, amp, ph0 = 0.001, 0.57, 20.0, 30.0, 0.3
    for t in (21.0, 33.3):
        # the phase after D, by hand: 2 pi (f0 D + (f1 - f0) D / 2 + f1 (t - D)) + ph0
        ph = 2 * math.pi * (f0 * D + 0.5 * (f1 - f0) * D + f1 * (t - D)) + ph0
        y, yd, ydd = ref.chirp(t, f0, f1, D, amp, ph0)
        w = 2 * math.pi * f1
        assert y == pytest.approx(amp * math.sin(ph), rel=1e-12, abs=1e-12)
        assert yd == pytest.approx(amp * w * math.cos(ph), rel=1e-12, abs=1e-12)
        assert ydd == pytest.approx(-amp * w * w * math.sin(ph), rel=1e-12, abs=1e-12)


def test_the_disk_cache_is_off_with_the_switch_and_keyed_by_the_versions(monkeypatch, tmp_path):
    monkeypatch.setenv("LOOPLAB_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("LOOPLAB_NUMBA_CACHE", raising=False)
    on = ref._disk_path(0.016, 0.2)
    assert on is not None and on.startswith(str(tmp_path))
    monkeypatch.setattr(ref.np, "__version__", "0.0.0-another")
    assert ref._disk_path(0.016, 0.2) != on  # another numpy: another file, a stale one never read
    monkeypatch.setenv("LOOPLAB_NUMBA_CACHE", "0")
    assert ref._disk_path(0.016, 0.2) is None


def test_the_chirp_record_is_frozen():
    c = ref.Chirp()
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.f1 = 1.0  # type: ignore[misc]
