"""The orifice law of :mod:`looplab.plants.fluid_power.orifice` at small pressure drops, where
the turbulent root ``Q = C a sign(dp) sqrt(|dp|)`` and its laminar cubic below ``dp_lin`` are
checked against the closed forms of the module docstring, typed here (drops below 1 Pa and
inside the band included: the chapter's rig passes through them at every reversal)."""

from __future__ import annotations

import math

import pytest

from looplab.plants.fluid_power.orifice import sqrt_signed, sqrt_signed_smooth


@pytest.mark.parametrize("dp, want", [(0.25, 0.5), (-0.25, -0.5), (0.0, 0.0), (1.0, 1.0), (-4.0, -2.0), (9e6, 3e3)])
def test_signed_root_at_drops_around_and_below_one_pascal(dp, want):
    assert sqrt_signed(dp) == want


def _cubic(dp, d):
    """The module docstring's laminar branch, typed: ``x (3 - |x|/d) / (2 sqrt(d))``."""
    return dp * (3.0 - abs(dp) / d) / (2.0 * math.sqrt(d))


@pytest.mark.parametrize("d", [0.5, 4.0, 1e4])
def test_smooth_root_is_the_cubic_inside_its_band(d):
    for frac in (0.01, 0.3, 0.7, 0.999):
        for sign in (1.0, -1.0):
            dp = sign * frac * d
            assert sqrt_signed_smooth(dp, d) == pytest.approx(_cubic(dp, d), rel=1e-14)
    # at the band's edge it is the root itself (the docstring's "at and above dp_lin", exactly:
    # the cubic there is d / sqrt(d), one rounding away from sqrt(d) at d = 0.5), and beyond
    assert sqrt_signed_smooth(d, d) == sqrt_signed(d)
    assert sqrt_signed_smooth(-d, d) == sqrt_signed(-d)
    assert sqrt_signed_smooth(-1.5 * d, d) == pytest.approx(-math.sqrt(1.5 * d), rel=1e-15)


def test_no_band_at_zero_or_negative_dp_lin_is_the_plain_root():
    for d in (0.0, -1.0, -1e4):
        for dp in (0.25, -0.25, 3.0, -3e5):
            assert sqrt_signed_smooth(dp, d) == sqrt_signed(dp)
