"""How real is the paper's DFS result? Its point k = 55 N m/rad, tau = 5 ms under the
assumptions a practitioner would not make (docs/delay-stability.md, Sec. 9).

Each case changes one scenario option and says whether the paper's point stays stable and
with what margin:

* :func:`computation_delay_case`: ``[actuator] delay_samples``, the sampled loop lifted with
  the command buffer (Eq. (D15));
* :func:`modal_damping_case`: ``model.damping.kind = "modal"`` with 5 or more modes, the
  continuous and the sampled analysis, and :func:`dfs_damping_band`, the sign of the damping
  the DFS term adds to each mode from its phase at the modal frequency;
* :func:`quantisation_case`: ``[noise] hub_angle_counts_per_rev``, by simulation;
* :func:`constant_torque_case`: ``[disturbance] torque``, the drift rate of
  :func:`drift_rate` against simulation;
* :func:`rest_angle`: where DFS leaves the hub (the closed form, Eq. (D17)).

:func:`dfs_realism` runs them all; ``python -m flexarm stability --realism`` prints them and
the report's stability section shows them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexarm import _core
from flexarm.config import Scenario
from flexarm.exceptions import NumericalError
from flexarm.simulation import run
from flexarm.stability import delay_stability

__all__ = [
    "CASES",
    "COMMAND",
    "RealismCase",
    "computation_delay_case",
    "constant_torque_case",
    "critical_modal_ratio",
    "dfs_damping_band",
    "dfs_realism",
    "drift_rate",
    "modal_damping_case",
    "quantisation_case",
    "rest_angle",
    "rest_angle_case",
]

#: The command that prints every case.
COMMAND = "python -m flexarm stability --realism"

#: Encoder resolutions simulated, counts per revolution (a 1024-line encoder read x4 is 4096).
ENCODER_COUNTS = (1024, 4096, 16384)

#: The constant hub torque of the disturbance case, N m: a small steady load (friction, a
#: cable), the torque DFS applies to a 0.2 mrad difference theta(t) - theta(t - tau).
DISTURBANCE_TORQUE = 0.01

#: Modes of the modal-damping case; its ratio is the one the scenario gives flexible mode 1,
#: then on every mode (the 5th and 6th lie above the band of negative DFS damping's edge).
MODAL_MODES = 6


@dataclass(frozen=True)
class RealismCase:
    """One realism option at the paper's DFS point.

    Attributes
    ----------
    option : str
        What is changed.
    setting : str
        The scenario key and value.
    stable : bool or None
        Whether the paper's point stays stable (None: not a stability question).
    margin : str
        The margin, in words with units.
    values : dict
        The numbers behind it (JSON-ready).
    """

    option: str
    setting: str
    stable: bool | None
    margin: str
    values: dict[str, Any] = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        """The paper's point under this option, in words ("-" if not a stability question)."""
        if self.stable is None:
            return "-"
        if self.stable:
            return "stays stable"
        if self.values.get("continuous_stable"):
            return "unstable as sampled (the continuous loop is stable)"
        return "unstable"

    def to_dict(self) -> dict[str, Any]:
        return {
            "option": self.option,
            "setting": self.setting,
            "stable": self.stable,
            "verdict": self.verdict,
            "margin": self.margin,
            **self.values,
        }


def _dfs(scenario: Scenario) -> tuple[float, float, int]:
    dfs = scenario.tables.controllers["dfs"]
    return float(dfs.k), float(dfs.tau_s), round(dfs.tau_s * scenario.rate_hz)


def rest_angle(model: Any, k: float, tau: float, x0: np.ndarray) -> float:
    """Where the DFS loop leaves the hub angle, rad (docs/delay-stability.md, Eq. (D17)).

    theta_inf = theta(0) + (H(0) + alpha M_0q q(0)) / (k tau + alpha J), with H(0) = M[0, :]
    Q'(0) the angular momentum about the hub, J = M[0, 0] and alpha the Rayleigh mass
    coefficient (0 for stiffness-proportional and modal damping). Exact for the continuous
    loop and for the sampled loop with any computation delay, when the loop is stable.

    Parameters
    ----------
    model : AmmModel
    k : float
        DFS gain, N m/rad.
    tau : float
        Delay, s (d / rate for the sampled loop).
    x0 : ndarray
        Initial state in block order [theta, q, theta', q'].
    """
    M = np.asarray(model.mass)
    nc = M.shape[0]
    x = np.asarray(x0, dtype=float)
    momentum = float(M[0] @ x[nc:])
    alpha = float(model.rayleigh_alpha)
    return float(x[0] + (momentum + alpha * (M[0, 1:] @ x[1:nc])) / (k * tau + alpha * M[0, 0]))


def drift_rate(model: Any, k: float, tau: float, torque: float) -> float:
    """The hub's steady drift under a constant torque d, rad/s: v = d / (k tau + alpha J)
    (docs/delay-stability.md, Eq. (D16)); DFS has no action at DC."""
    M = np.asarray(model.mass)
    return float(torque / (k * tau + float(model.rayleigh_alpha) * M[0, 0]))


def dfs_damping_band(model: Any, k: float, tau: float) -> list[dict[str, float]]:
    """The damping the DFS term adds to each flexible mode, to first order, from its phase.

    On theta = e^{j w t} the law u = -k (1 - e^{-j w tau}) theta is a stiffness
    k (1 - cos w tau) and a damper c = k sin(w tau) / w on the hub: negative for
    1/(2 tau) < f < 1/tau. For a mass-normalised mode with hub component p the added damping
    ratio is k p^2 sin(w tau) / (2 w^2) (docs/delay-stability.md, Eq. (D18)). Computed from
    the undamped modes (scipy.linalg.eigh of K, M), independent of the delay analysis.

    Returns
    -------
    list of dict
        Per flexible mode: ``frequency_hz``, ``phase_rad`` (w tau), ``added_damping_ratio``.
    """
    from scipy.linalg import eigh  # SciPy: only where the band is computed

    w2, V = eigh(np.asarray(model.stiffness), np.asarray(model.mass))
    out = []
    for i in range(1, len(w2)):  # the first is the rigid mode
        w = math.sqrt(max(w2[i], 0.0))
        p = float(V[0, i])
        out.append(
            {
                "frequency_hz": w / (2 * math.pi),
                "phase_rad": w * tau,
                "added_damping_ratio": k * p * p * math.sin(w * tau) / (2 * w * w),
            }
        )
    return out


def _dominant_hz(sampled: Any) -> float:
    """The frequency of the sampled loop's largest eigenvalue (z = 1 left out), Hz."""
    return abs(float(np.angle(sampled.eigenvalues[0]))) * sampled.rate_hz / (2 * math.pi)


#: The computation delays scanned for the largest one the paper's point tolerates, samples.
_MAX_COMPUTATION_DELAY = 20


def computation_delay_case(scenario: Scenario, samples: int = 1) -> RealismCase:
    """The sampled loop with ``samples`` periods between measurement and actuation."""
    k, _, d = _dfs(scenario)
    loop = _core.dfs_delay_loop(scenario.model, k)
    fs = scenario.rate_hz
    base = _core.analyze_sampled_loop(loop, d, fs)
    r = _core.analyze_sampled_loop(loop, d, fs, computation_delay_samples=samples)
    margin = r.max_stable_delay_samples - d
    # the largest computation delay the paper's d tolerates (-1: not even none)
    tolerated = -1
    for c in range(_MAX_COMPUTATION_DELAY + 1):
        if not _core.analyze_sampled_loop(loop, d, fs, 1, computation_delay_samples=c).stable:
            break
        tolerated = c
    return RealismCase(
        "computation delay",
        f"[actuator] delay_samples = {samples}",
        bool(r.stable),
        f"sampled: spectral radius {r.spectral_radius:.5f} (without the delay "
        f"{base.spectral_radius:.5f}), its mode at {_dominant_hz(r):.4g} Hz; stable up to "
        f"d = {r.max_stable_delay_samples} samples (without: {base.max_stable_delay_samples}), "
        f"the paper's d = {d}: margin {margin:+d} sample(s); the paper's d tolerates a "
        f"computation delay of {tolerated} sample(s) at most",
        {
            "max_stable_computation_delay_samples": tolerated,
            "computation_delay_samples": samples,
            "spectral_radius": r.spectral_radius,
            "spectral_radius_without": base.spectral_radius,
            "dominant_frequency_hz": _dominant_hz(r),
            "max_stable_delay_samples": r.max_stable_delay_samples,
            "max_stable_delay_samples_without": base.max_stable_delay_samples,
            "margin_samples": margin,
        },
    )


def _modal_scenario(scenario: Scenario, n_modes: int, ratio: float) -> Scenario:
    return scenario.with_overrides(
        {
            "model.n_modes": max(n_modes, scenario.n_modes),
            "model.damping.kind": "modal",
            "model.damping.ratios": [ratio],
        }
    )


def critical_modal_ratio(
    scenario: Scenario, n_modes: int = MODAL_MODES, sampled: bool = True, tol: float = 1e-4
) -> float:
    """The smallest constant modal damping ratio for which the paper's point is stable: the
    sampled loop's spectral radius (or, with ``sampled=False``, the continuous loop's
    spectral abscissa) crosses the boundary there; by bisection on [0, 0.5].

    Raises
    ------
    NumericalError
        If the loop is not stable at zeta = 0.5 either.
    """
    k, tau, d = _dfs(scenario)

    def stable(ratio: float) -> bool:
        model = _modal_scenario(scenario, n_modes, ratio).model
        loop = _core.dfs_delay_loop(model, k)
        if sampled:
            return bool(_core.analyze_sampled_loop(loop, d, scenario.rate_hz, 1).stable)
        roots = _core.rightmost_roots(loop, tau, count=1)
        return bool(roots.spectral_abscissa < 0.0)

    lo, hi = 0.0, 0.5
    if not stable(hi):
        raise NumericalError(
            f"the DFS point k = {k:g}, tau = {tau:g} s is unstable even with modal damping 0.5"
        )
    if stable(lo):
        return 0.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if stable(mid) else (mid, hi)
    return hi


def _critical_or_none(scenario: Scenario, n_modes: int, sampled: bool) -> float | None:
    """critical_modal_ratio, or None at a point that no ratio up to 0.5 makes stable."""
    try:
        return critical_modal_ratio(scenario, n_modes, sampled=sampled)
    except NumericalError:
        return None


def _zeta_words(ratio: float | None) -> str:
    return f"zeta >= {ratio:.4f}" if ratio is not None else "no zeta up to 0.5"


def modal_damping_case(
    scenario: Scenario, n_modes: int = MODAL_MODES, ratio: float | None = None
) -> RealismCase:
    """Constant modal damping ``ratio`` on every flexible mode (default: the ratio the
    scenario gives flexible mode 1), ``n_modes`` modes."""
    k, tau, d = _dfs(scenario)
    if ratio is None:
        ratio = float(scenario.model.damping_ratios[0])
    s = _modal_scenario(scenario, n_modes, ratio)
    model = s.model
    r = delay_stability(model, k=k, tau=tau, rate_hz=s.rate_hz, roots=2 * model.n_modes)
    sampled = r.sampled
    first = r.first_critical_delay_s
    band = dfs_damping_band(model, k, tau)
    lo, hi = 1.0 / (2 * tau), 1.0 / tau
    in_band = [i + 1 for i, m in enumerate(band) if lo < m["frequency_hz"] < hi]
    stable = bool(r.stable) and bool(r.stable_by_roots) and bool(sampled.stable)
    zeta_sampled = _critical_or_none(scenario, n_modes, sampled=True)
    zeta_continuous = _critical_or_none(scenario, n_modes, sampled=False)
    continuous = (
        f"continuous: spectral abscissa {r.spectral_abscissa:.4g} 1/s, first critical delay "
        + (f"{first * 1e3:.4g} ms (margin {(first - tau) * 1e3:+.3g} ms)" if first else "none")
    )
    return RealismCase(
        "modal damping",
        f'model.damping.kind = "modal", ratios = [{ratio:.4g}], n_modes = {model.n_modes}',
        stable,
        f"{continuous}; sampled: spectral radius {sampled.spectral_radius:.5f}, its mode at "
        f"{_dominant_hz(sampled):.4g} Hz, stable up to d = {sampled.max_stable_delay_samples} "
        f"(margin {sampled.max_stable_delay_samples - d:+d} sample(s)); stable only with "
        f"{_zeta_words(zeta_sampled)} on every mode (continuous: "
        f"{_zeta_words(zeta_continuous)}); "
        f"flexible modes in the band {lo:g}-{hi:g} Hz of negative DFS damping: "
        f"{in_band or 'none'}",
        {
            "n_modes": model.n_modes,
            "ratio": ratio,
            "continuous_stable": bool(r.stable),
            "spectral_abscissa": r.spectral_abscissa,
            "first_critical_delay_s": first,
            "sampled_spectral_radius": sampled.spectral_radius,
            "dominant_frequency_hz": _dominant_hz(sampled),
            "max_stable_delay_samples": sampled.max_stable_delay_samples,
            "critical_ratio_sampled": zeta_sampled,
            "critical_ratio_continuous": zeta_continuous,
            "band_hz": [lo, hi],
            "modes_in_band": in_band,
            "band": band,
        },
    )


def quantisation_case(scenario: Scenario, counts: tuple[int, ...] = ENCODER_COUNTS) -> RealismCase:
    """The paper's DFS run with the hub angle read by an encoder of ``counts`` per revolution:
    the residual tip vibration (max |w(L)| over the second half of the run) against the exact
    reading, the torque step k q, and whether the DFS torque has fallen silent (the hub moves
    less than one count in tau: the dead band that leaves the vibration to the structure)."""
    k, _, _ = _dfs(scenario)
    exact = run(scenario, "dfs")
    keep = exact.time >= 0.5 * exact.time[-1]
    last = exact.time >= 0.75 * exact.time[-1]
    base = float(np.max(np.abs(exact.outputs[keep, 2])))
    rows = []
    for n in counts:
        t = run(scenario.with_overrides({"noise.hub_angle_counts_per_rev": n}), "dfs")
        rows.append(
            {
                "counts_per_rev": n,
                "torque_step_n_m": k * 2 * math.pi / n,
                "residual_tip_m": float(np.max(np.abs(t.outputs[keep, 2]))),
                "silent": bool(np.all(t.control[last] == 0.0)),
            }
        )
    text = "; ".join(
        f"{r['counts_per_rev']} counts (torque step {r['torque_step_n_m'] * 1e3:.3g} mN m): "
        f"{r['residual_tip_m'] * 1e6:.3g} um" + (", DFS silent" if r["silent"] else "")
        for r in rows
    )
    return RealismCase(
        "encoder quantisation",
        "[noise] hub_angle_counts_per_rev = " + ", ".join(str(n) for n in counts),
        None,
        f"bounded; max |w(L)| over the second half of the run: exact reading "
        f"{base * 1e6:.3g} um; {text}. Once the hub moves less than a count in tau the DFS "
        "torque is zero and the vibration decays by the structural damping alone",
        {"residual_tip_exact_m": base, "runs": rows},
    )


def constant_torque_case(scenario: Scenario, torque: float = DISTURBANCE_TORQUE) -> RealismCase:
    """A constant hub torque from t = 0: the hub drifts at v = d / (k tau + alpha J)."""
    k, tau, _ = _dfs(scenario)
    v = drift_rate(scenario.model, k, tau, torque)
    t = run(scenario.with_overrides({"disturbance.torque": torque}), "dfs")
    keep = t.time >= 0.75 * t.time[-1]
    slope = float(np.polyfit(t.time[keep], t.states[keep, 0], 1)[0])
    return RealismCase(
        "constant torque",
        f"[disturbance] torque = {torque:g} N m",
        None,
        f"DFS has no action at DC: the hub drifts at v = d / (k tau) = {v:.5g} rad/s "
        f"(simulated {slope:.5g} rad/s); the deflection stays bounded",
        {"torque_n_m": torque, "drift_rate_rad_s": v, "simulated_drift_rad_s": slope},
    )


def rest_angle_case(scenario: Scenario) -> RealismCase:
    """Where the hub comes to rest: the closed form of :func:`rest_angle` beside the
    scenario's DFS run (its final hub angle)."""
    k, tau, _ = _dfs(scenario)
    x0 = scenario.initial_state
    theta = rest_angle(scenario.model, k, tau, x0)
    t = run(scenario, "dfs")
    final = float(t.states[-1, 0])
    return RealismCase(
        "hub rest angle",
        "(the scenario as it is)",
        None,
        f"theta_inf = theta(0) + H(0) / (k tau) = {theta:.6g} rad (simulated, at "
        f"t = {t.time[-1]:g} s: {final:.6g} rad); DFS does not bring the hub back to 0",
        {"rest_angle_rad": theta, "simulated_final_angle_rad": final},
    )


#: Every case: its name and the function computing it.
CASES = (
    ("computation delay", computation_delay_case),
    ("modal damping", modal_damping_case),
    ("encoder quantisation", quantisation_case),
    ("constant torque", constant_torque_case),
    ("hub rest angle", rest_angle_case),
)


def dfs_realism(scenario: Scenario) -> tuple[RealismCase, ...]:
    """Every realism case at the scenario's DFS point. A case that cannot be assessed there
    (its simulation diverges: the point is unstable to begin with) says so instead."""
    out = []
    for name, case in CASES:
        try:
            out.append(case(scenario))
        except NumericalError as err:
            out.append(RealismCase(name, "-", False, f"not assessed: {err}"))
    return tuple(out)
