"""A closed loop analysed as it runs, and where the open loop's free hub comes to rest.

:func:`analyse_loop` gives the stability of a controller's loop in continuous time and sampled
at the scenario's rate, and the frequency and damping ratio of each closed-loop mode: a measure
of vibration suppression that, unlike the PSD reduction of Fig. 9, depends neither on the
record length nor on how far the closed-loop peaks move from the open-loop bins.
:func:`free_hub_rest` is the closed form of where the free hub goes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexarm.config import Scenario
from flexarm.controllers.realization import realize
from flexarm.exceptions import InvalidParameterError
from flexarm.simulation import make_controller
from flexarm.stability import delay_stability

__all__ = ["LoopSummary", "analyse_loop", "free_hub_rest"]


@dataclass(frozen=True)
class LoopSummary:
    """One closed loop analysed as it runs: sampled at the scenario's rate.

    Attributes
    ----------
    continuous_stable : bool or None
        The continuous loop has every root in Re s < 0 (DFS: the delay analysis at its tau,
        which leaves aside the root at s = 0 that DFS keeps for every tau); the open loop's
        rigid root s = 0 makes it False. None for a law with a discrete state of its own
        (LQG's filter, DFS + PD's delay line), whose loop is the sampled one.
    sampled_radius : float
        Spectral radius of the sampled loop (DFS: the lifted loop, its persistent root z = 1
        left out; the open loop: 1).
    modes : tuple of (float, float)
        Every oscillatory closed-loop mode as (frequency, Hz; damping ratio -Re s / |s|), by
        frequency, with s = rate ln z from the sampled loop's eigenvalues (Im z > 0; the delay
        line's roots at z = 0 have no continuous image). A negative ratio grows.
    """

    continuous_stable: bool | None
    sampled_radius: float
    modes: tuple[tuple[float, float], ...]

    @property
    def stable(self) -> bool:
        return self.continuous_stable is not False and self.sampled_radius < 1.0

    @property
    def least_damping(self) -> float:
        """The smallest damping ratio of the oscillatory modes (the one that rings longest)."""
        return min((zeta for _, zeta in self.modes), default=math.nan)

    def to_dict(self) -> dict[str, Any]:
        return {
            "continuous_stable": self.continuous_stable,
            "sampled_spectral_radius": self.sampled_radius,
            "stable": self.stable,
            "modes": [{"frequency_hz": f, "damping_ratio": z} for f, z in self.modes],
            "least_damping_ratio": self.least_damping,
        }


def _modes(z: np.ndarray, rate_hz: float) -> tuple[tuple[float, float], ...]:
    """(frequency, damping ratio) of the sampled-loop eigenvalues with Im z > 0."""
    z = z[(np.abs(z) > 1e-12) & (z.imag > 1e-12)]
    s = np.log(z.astype(complex)) * rate_hz
    order = np.argsort(np.abs(s))
    return tuple((float(abs(v) / (2 * math.pi)), float(-v.real / abs(v))) for v in s[order])


def analyse_loop(scenario: Scenario, name: str, controller: Any = None) -> LoopSummary:
    """The loop of the controller ``name`` on the scenario's plant (its linearisation), as it
    runs: sampled at the scenario's rate (exact zero-order hold; the law's realisation,
    :mod:`flexarm.controllers.realization`; DFS: the lifted delay loop), and in continuous
    time (a static gain: eig(A - b K); DFS: the delay analysis at its tau).

    Parameters
    ----------
    scenario : Scenario
    name : str
        A registered controller whose law has a linear loop (every one but the saturated PD).
    controller : optional
        The C++ controller built from the scenario, if at hand.

    Raises
    ------
    InvalidParameterError
        For a controller without a linear loop (a saturation).
    """
    if controller is None:
        controller = make_controller(scenario, name)
    lin = scenario.linearization
    rate = scenario.rate_hz
    loop = realize(controller, lin)
    if loop is None or loop.saturates:
        raise InvalidParameterError(
            f"controller {name}: its loop is not one linear map (a law with limits is linear "
            "only within them)"
        )
    if loop.delay is not None:  # its exact analyses: the delay's roots and the lifted loop
        k, d = loop.delay
        analysis = delay_stability(lin, k=k, tau=d / rate, rate_hz=rate)
        assert analysis.sampled is not None
        z = np.asarray(analysis.sampled.eigenvalues)
        return LoopSummary(
            bool(analysis.stable), float(analysis.sampled.spectral_radius), _modes(z, rate)
        )
    sampled = loop.sampled(lin, rate)
    s = loop.continuous_eigenvalues(lin)
    continuous = None
    if s is not None:
        # strictly inside: the open loop's rigid root s = 0 (z = 1) is marginal, not stable
        scale = max(1.0, float(np.abs(s).max()))
        continuous = bool(np.all(s.real < -1e-12 * scale))
    return LoopSummary(continuous, sampled.spectral_radius, _modes(sampled.eigenvalues, rate))


def free_hub_rest(scenario: Scenario) -> tuple[float, float | None, float | None]:
    """(H0, drift rate, theta_inf) of the open loop's free hub from x0, kg m^2/s, rad/s and
    rad (docs/modelling-choices.md, "Where the free hub comes to rest"): the
    first row of M x'' + D x' + K x = e1 u has no stiffness, and D = alpha M + beta K, so
    p = M[0] q' obeys p' = -alpha p. With alpha = 0 p stays H0 and theta drifts at H0 / M_00
    once the vibration has died; with alpha > 0, M[0] q tends to M[0] q0 + H0 / alpha."""
    model = scenario.model
    mass = np.asarray(model.mass)
    n1 = scenario.n_modes + 1
    x0 = scenario.initial_state
    q0, v0 = x0[:n1], x0[n1:]
    h0 = float(mass[0] @ v0)
    alpha = float(model.rayleigh_alpha)
    at_rest = float(mass[0] @ q0) / mass[0, 0]
    if alpha == 0.0:
        if abs(h0) > 1e-12 * float(np.abs(mass[0]) @ np.abs(v0)):
            return h0, h0 / mass[0, 0], None
        return h0, None, at_rest
    return h0, None, at_rest + h0 / (alpha * mass[0, 0])
