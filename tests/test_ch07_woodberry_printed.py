"""The Wood-Berry column and chapter 7's Eq. 53 against the typed transfer matrices.

Wood & Berry (1973)::

    [xD]   [ 12.8 e^-s /(16.7 s + 1)   -18.9 e^-3s/(21 s + 1)  ] [R]
    [xB] = [ 6.6 e^-7s /(10.9 s + 1)   -19.4 e^-3s/(14.4 s + 1)] [S]

Chapter 7's Eq. 53 (seed 1) prints, verbatim::

    P(s) = [ 12.8/(1+16.7s) e^{-s}    18.9/(1+21s) e^{-3s} ;  6/0.1 e^{-7s}    19.4/(1+14.4s) e^{-3s} ]

"obtained from ... Wood and Berry's ... by changing the sign of the (1, 2) and (2, 2)
elements"; its garbled P21 is read as Wood and Berry's 6.6 e^-7s/(10.9 s + 1). Every
coefficient of the module's parameters is compared with these, and the engine plant with
the closed forms: the frequency response ``k e^{-j w theta}/(T j w + 1)`` of each element,
and the exact step response of each element sampled through its dead time.
"""

from __future__ import annotations

import numpy as np
import pytest

from looplab.engine.linearize import linearize_plant
from looplab.plants.wood_berry import CH07_EQ53, WoodBerryParams, wood_berry

#: (gain, time constant min, dead time min) per element (output i, input j), Wood & Berry 1973
WOOD_BERRY_1973 = {
    (0, 0): (12.8, 16.7, 1.0),
    (0, 1): (-18.9, 21.0, 3.0),
    (1, 0): (6.6, 10.9, 7.0),
    (1, 1): (-19.4, 14.4, 3.0),
}
#: Eq. 53 as printed where it is legible; P21 from Wood & Berry (the print is garbled)
EQ53 = {
    (0, 0): (12.8, 16.7, 1.0),
    (0, 1): (18.9, 21.0, 3.0),
    (1, 0): (6.6, 10.9, 7.0),
    (1, 1): (19.4, 14.4, 3.0),
}
FIELDS = {(0, 0): "11", (0, 1): "12", (1, 0): "21", (1, 1): "22"}
W = np.array([0.003, 0.03, 0.1, 0.3, 1.0, 3.0])


def _as_table(p: WoodBerryParams) -> dict:
    return {ij: (getattr(p, "k" + f), getattr(p, "T" + f), getattr(p, "theta" + f)) for ij, f in FIELDS.items()}


@pytest.mark.parametrize(
    "params, typed", [(WoodBerryParams(), WOOD_BERRY_1973), (CH07_EQ53, EQ53)], ids=["1973", "eq53"]
)
def test_every_coefficient_is_the_typed_one(params, typed):
    got = _as_table(params)
    for ij, want in typed.items():
        assert got[ij] == want, f"element {ij}: {got[ij]} != {want}"


def test_eq53_differs_from_wood_berry_only_by_the_two_signs():
    a, b = _as_table(WoodBerryParams()), _as_table(CH07_EQ53)
    for ij in FIELDS:
        ka, Ta, tha = a[ij]
        kb, Tb, thb = b[ij]
        assert (Ta, tha) == (Tb, thb)
        assert kb == (-ka if ij[1] == 1 else ka)


@pytest.mark.parametrize(
    "params, typed", [(WoodBerryParams(), WOOD_BERRY_1973), (CH07_EQ53, EQ53)], ids=["1973", "eq53"]
)
def test_the_engine_plant_has_the_typed_frequency_response(params, typed):
    lin = linearize_plant(wood_berry(params), x0=np.zeros(wood_berry(params).nx), u0=np.zeros(2))
    G = lin.frequency_response(W)
    for (i, j), (k, T, th) in typed.items():
        want = k * np.exp(-1j * W * th) / (T * 1j * W + 1)
        np.testing.assert_allclose(G[:, i, j], want, rtol=1e-7, err_msg=f"element {(i, j)}")


def test_the_sampled_eq53_plant_is_the_exact_step_response_of_every_element():
    """Each element's unit step response, sampled at 0.5 min, is ``k (1 - e^{-(t - theta)/T})``
    after its dead time and 0 before (theta and the period commensurate: exact sampling)."""
    import control

    lin = linearize_plant(wood_berry(CH07_EQ53), x0=np.zeros(wood_berry(CH07_EQ53).nx), u0=np.zeros(2))
    Ts = 0.5
    k = np.arange(0, 80)
    _, y = control.step_response(lin.discretize(Ts), T=k * Ts)
    t = k * Ts
    for (i, j), (kk, T, th) in EQ53.items():
        exact = np.where(t > th, kk * (1 - np.exp(-np.clip(t - th, 0, None) / T)), 0.0)
        np.testing.assert_allclose(y[i, j], exact, atol=1e-6 * abs(kk), err_msg=f"element {(i, j)}")
