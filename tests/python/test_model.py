"""The AMM model through the bindings, against independent references."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, linalg, optimize

import flexarm


def textbook_mode(beta_l: float, length: float):
    """Classical clamped-free shape, fine for low modes where cosh/sinh do not cancel."""
    sigma = (math.cosh(beta_l) + math.cos(beta_l)) / (math.sinh(beta_l) + math.sin(beta_l))
    b = beta_l / length

    def phi(x: float) -> float:
        z = b * x
        return math.cosh(z) - math.cos(z) - sigma * (math.sinh(z) - math.sin(z))

    return phi


def roots_clamped_free(n: int) -> list[float]:
    f = lambda b: 1 + math.cos(b) * math.cosh(b)  # noqa: E731
    return [
        optimize.brentq(f, (i + 0.5) * math.pi - 1.3, (i + 0.5) * math.pi + 0.5 if i else 2.5)
        for i in range(n)
    ]


def test_eigenvalues_match_brentq_on_the_textbook_equation():
    for i, root in enumerate(roots_clamped_free(6), start=1):
        assert flexarm.clamped_free_eigenvalue(i) == pytest.approx(root, rel=1e-12)


def test_mass_matrix_against_quadrature_of_textbook_modes():
    beam = flexarm.BeamParameters()
    beam.payload_mass = 0.03
    beam.payload_inertia = 2e-5
    n = 3
    model = flexarm.AmmModel(beam, n, "classical", flexarm.Damping.rayleigh(0.0, 0.0))
    L, rho_a = beam.length, beam.density * beam.width * beam.thickness
    phis = [textbook_mode(r, L) for r in roots_clamped_free(n)]
    dphi_tip = [
        (p(L) - p(L - 1e-6)) / 1e-6
        for p in phis  # slope at the tip, one-sided difference
    ]
    expected = np.zeros((n + 1, n + 1))
    expected[0, 0] = (
        beam.hub_inertia + rho_a * L**3 / 3 + beam.payload_mass * L**2 + beam.payload_inertia
    )
    for i, p in enumerate(phis):
        expected[0, i + 1] = expected[i + 1, 0] = (
            rho_a * integrate.quad(lambda x: x * p(x), 0, L, epsabs=1e-13)[0]
            + beam.payload_mass * L * p(L)
            + beam.payload_inertia * dphi_tip[i]
        )
        for j, q in enumerate(phis):
            expected[i + 1, j + 1] = (
                rho_a * integrate.quad(lambda x: p(x) * q(x), 0, L, epsabs=1e-13, limit=200)[0]
                + beam.payload_mass * p(L) * q(L)
                + beam.payload_inertia * dphi_tip[i] * dphi_tip[j]
            )
    np.testing.assert_allclose(model.mass, expected, rtol=1e-5, atol=1e-9)


def test_huge_hub_inertia_gives_the_clamped_free_frequencies():
    # With the hub locked the clamped-free modes are the exact eigenfunctions, so the AMM
    # frequencies are beta_i^2 sqrt(EI / rho A) whatever n.
    beam = flexarm.BeamParameters()
    beam.hub_inertia = 1e9
    model = flexarm.AmmModel(beam, 4, "unit_tip", flexarm.Damping.rayleigh(0.0, 0.0))
    ei, rho_a = beam.flexural_rigidity, beam.mass_per_length
    expected = [(r / beam.length) ** 2 * math.sqrt(ei / rho_a) for r in roots_clamped_free(4)]
    np.testing.assert_allclose(model.natural_frequencies, expected, rtol=1e-7)


def test_frequencies_converge_from_above_with_more_modes():
    beam = flexarm.BeamParameters()
    previous = None
    for n in range(1, 9):
        f = flexarm.AmmModel(beam, n).natural_frequencies
        if previous is not None:
            # Rayleigh-Ritz: adding a mode never raises a frequency
            assert np.all(f[: n - 1] <= previous * (1 + 1e-12))
        previous = f


def test_state_space_against_scipy():
    model = flexarm.AmmModel(flexarm.BeamParameters(), 3)
    m_inv = linalg.inv(model.mass)
    nc = 4
    A = np.block(
        [[np.zeros((nc, nc)), np.eye(nc)], [-m_inv @ model.stiffness, -m_inv @ model.damping]]
    )
    np.testing.assert_allclose(model.A, A, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(model.B[nc:, 0], m_inv[:, 0], rtol=1e-12)
    # damping ratios from the eigenvalues of A
    lam = linalg.eigvals(model.A)
    lam = lam[lam.imag > 1e-6]
    zeta = np.sort(-lam.real / np.abs(lam))
    np.testing.assert_allclose(zeta, np.sort(model.damping_ratios), rtol=1e-8)


def test_bad_parameters_raise_value_errors_that_name_them():
    beam = flexarm.BeamParameters()
    beam.youngs_modulus = -71e9
    with pytest.raises(
        ValueError, match=r"beam.youngs_modulus must be finite and > 0, got -7.1e\+10"
    ):
        flexarm.AmmModel(beam, 2)
    with pytest.raises(flexarm.InvalidParameterError, match="n_modes"):
        flexarm.AmmModel(flexarm.BeamParameters(), 0)
    with pytest.raises(ValueError, match="normalization"):
        flexarm.AmmModel(flexarm.BeamParameters(), 2, "tip")
