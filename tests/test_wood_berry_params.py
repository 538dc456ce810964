"""WoodBerryParams' checks: the time constants of Wood and Berry's first-order elements must
be > 0 min, the dead times >= 0 min, every number finite; the parameters are immutable (the
plant and its printed coefficients are built from them once)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from looplab.plants.wood_berry.model import WoodBerryParams

T_NAMES = ("T11", "T12", "T21", "T22")
THETA_NAMES = ("theta11", "theta12", "theta21", "theta22")
K_NAMES = ("k11", "k12", "k21", "k22")


@pytest.mark.parametrize("name", T_NAMES)
@pytest.mark.parametrize("value", [0.0, -1.0, -0.5])
def test_a_time_constant_must_be_positive(name, value):
    with pytest.raises(ValueError, match=name):
        WoodBerryParams(**{name: value})


@pytest.mark.parametrize("name", THETA_NAMES)
@pytest.mark.parametrize("value", [-1.0, -0.5, -2.0])
def test_a_dead_time_must_not_be_negative(name, value):
    with pytest.raises(ValueError, match=name):
        WoodBerryParams(**{name: value})


def test_the_boundary_values_are_allowed():
    # a zero dead time (a delay-free element) and small time constants are valid plants
    p = WoodBerryParams(theta11=0.0, theta12=0.5, theta21=0.0, theta22=0.5, T11=0.5, T12=1.0, T21=0.5, T22=1e-3)
    assert (p.theta11, p.theta12, p.T11, p.T22) == (0.0, 0.5, 0.5, 1e-3)
    # gains of either sign, zero included (Eq. 53's sign change is a valid parameter set)
    assert WoodBerryParams(k11=0.0, k12=18.9, k22=19.4).k11 == 0.0


@pytest.mark.parametrize("name", K_NAMES + T_NAMES + THETA_NAMES)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_every_number_must_be_finite(name, value):
    with pytest.raises(ValueError, match=name):
        WoodBerryParams(**{name: value})


def test_source_is_free_text_and_the_parameters_are_frozen():
    p = WoodBerryParams(source="my column")
    assert p.source == "my column"
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.T11 = 1.0  # type: ignore[misc]
