"""The chapter-8 link's assumed modes (plants/flexible_arm/beam.py) against independent values:
textbook roots, the boundary conditions of Eqs. 5-8, orthogonality, the cantilever's static
deflection and the pinned-free beam that the hub-free model becomes without hub and tip mass."""

import math

import numpy as np
import pytest
from scipy.linalg import eigh

from looplab.plants.flexible_arm.beam import assumed_modes, frequency_function, roots, shape

EI, RHO, L = 5.41, 0.2332, 1.0  # the adopted beam (sources note, Ch 8 (a))


def test_roots_without_tip_mass_are_the_textbook_clamped_free_values():
    # beta_n L of a clamped-free beam (sources note, Ch 8 checks): 1.8751, 4.6941, 7.8548
    b = roots(3, 0.0)
    assert np.allclose(b, [1.8751, 4.6941, 7.8548], atol=0.5e-4, rtol=0)


def test_root_with_tip_mass_equal_to_the_beam_mass_is_blevins_value():
    # Blevins, Formulas for natural frequency and mode shape, clamped-free with tip mass,
    # m_t / (rho L) = 1: lambda_1 = 1.2479; the tip mass lowers every root
    b = roots(3, 1.0)
    assert abs(b[0] - 1.2479) <= 0.5e-4
    assert np.all(b < roots(3, 0.0))


@pytest.mark.parametrize("m_t", [0.0, 0.25, 0.5, 2.0])
def test_shapes_satisfy_the_boundary_conditions_of_eqs_5_to_8(m_t):
    # clamped root (Eqs. 5-6), no moment at the tip (Eq. 7), the tip mass's shear (Eq. 8):
    # EI phi'''(L) = -m_t omega^2 phi(L) with omega^2 = EI beta^4 / (rho L^4)
    for b in roots(5, m_t / (RHO * L)):
        scale = abs(shape(b, 1.0))
        assert abs(shape(b, 0.0)) < 1e-12 * scale
        assert abs(shape(b, 0.0, 1)) < 1e-12 * scale * b
        assert abs(shape(b, 1.0, 2)) < 1e-11 * scale * b**2
        om2 = EI * b**4 / (RHO * L**4)
        shear = EI * shape(b, 1.0, 3) / L**3
        assert abs(shear + m_t * om2 * shape(b, 1.0)) < 1e-11 * EI * b**3 / L**3  # the raw shapes are O(1)


def test_a_tip_mass_term_ten_percent_off_breaks_the_tip_condition():
    # the frequency equation's mu-term 10 % too large: its roots no longer satisfy Eq. 8
    mu = 0.5 / (RHO * L)
    from scipy.optimize import brentq

    wrong = brentq(lambda b: frequency_function(b, 1.1 * mu), 0.1, math.pi)
    om2 = EI * wrong**4 / (RHO * L**4)
    shear = EI * shape(wrong, 1.0, 3) / L**3
    assert abs(shear + 0.5 * om2 * shape(wrong, 1.0)) > 1e-3 * abs(shear)


def test_galerkin_mass_is_diagonal_and_stiffness_gives_the_clamped_frequencies():
    # the modes with tip mass are orthogonal in int rho phi_i phi_j + m_t phi_i(L) phi_j(L):
    # the quadrature of the shapes finds it only if the roots and shapes are right
    m = assumed_modes(6, EI, RHO, L, 0.005, 0.5)
    mq, kq = m.M[1:, 1:], m.K[1:, 1:]
    off = mq - np.diag(np.diag(mq))
    assert np.max(np.abs(off)) < 1e-10 * np.max(np.diag(mq))
    assert np.max(np.abs(kq - np.diag(np.diag(kq)))) < 1e-9 * np.max(np.diag(kq))
    assert np.allclose(np.diag(kq) / np.diag(mq), m.omega**2, rtol=1e-9)
    assert np.allclose(m.tip, 1.0)


def test_static_tip_deflection_is_PL3_over_3EI():
    # hub held, tip force P: K q = P phi(L) = P, delta(L) = sum q_i -> P L^3 / (3 EI) (from below:
    # a Ritz model is too stiff), whatever the tip mass
    exact = L**3 / (3 * EI)
    prev = 0.0
    for n in (1, 2, 4, 8, 12):
        m = assumed_modes(n, EI, RHO, L, 0.005, 0.5)
        d = float(np.sum(1.0 / np.diag(m.K)[1:]))
        assert prev < d < exact
        prev = d
    assert abs(prev / exact - 1) < 5e-5


def _pinned_free_beta(M, K):
    try:
        w = np.sqrt(np.abs(eigh(K, M, eigvals_only=True)))
    except np.linalg.LinAlgError:  # a mass matrix no longer positive definite: as wrong as it gets
        return np.full(2, np.inf)
    return np.sqrt(w[1:3] * L**2 / math.sqrt(EI / RHO))


def test_hub_free_without_hub_and_tip_mass_is_the_pinned_free_beam():
    # no hub inertia, no tip mass, the hub free: the pinned-free beam, beta L = 3.9266, 7.0686
    # (sources note, Ch 8 checks). This checks m_tt (rho L^3 / 3) and the coupling m_tq.
    m = assumed_modes(10, EI, RHO, L, 1e-12, 0.0)
    assert np.allclose(_pinned_free_beta(m.M, m.K), [3.9266, 7.0686], atol=0.5e-4, rtol=0)


@pytest.mark.parametrize("entry", ["m_tt", "m_tq", "M_qq", "K"])
def test_a_ten_percent_error_in_a_galerkin_coefficient_fails_the_pinned_free_check(entry):
    m = assumed_modes(10, EI, RHO, L, 1e-12, 0.0)
    M, K = m.M.copy(), m.K.copy()
    if entry == "m_tt":
        M[0, 0] *= 1.1
    elif entry == "m_tq":
        M[0, 1:] *= 1.1
        M[1:, 0] *= 1.1
    elif entry == "M_qq":
        M[1:, 1:] *= 1.1
    else:
        K *= 1.1
    err = np.max(np.abs(_pinned_free_beta(M, K) - [3.9266, 7.0686]))
    assert err > 1e-2


def test_first_coupled_frequency_converges_from_above_with_the_modes():
    f = []
    for n in (1, 2, 3, 4, 6, 8):
        m = assumed_modes(n, EI, RHO, L, 0.005, 0.5)
        f.append(math.sqrt(eigh(m.K, m.M, eigvals_only=True)[1]))
    d = np.diff(f)
    assert np.all(d <= 1e-12 * f[0])  # Rayleigh-Ritz: never below the true value, falling
    assert abs(f[-1] - f[-2]) < 1e-6 * f[-1]


def test_bad_mode_count_is_refused():
    with pytest.raises(ValueError, match="modes=0"):
        roots(0)
