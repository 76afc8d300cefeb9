"""Figure builders: each returns a matplotlib Figure and never shows it."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from flexarm.analysis.psd import Spectrum
from flexarm.simulation import Trajectory

__all__ = ["reduction_bar_figure", "response_figure"]

LABELS = {
    "open": "open loop",
    "dfs": "DFS",
    "lqr": "LQR (designed)",
    "lqr-paper": "LQR (paper's gain)",
    "pd": "PD",
}


def label(controller: str) -> str:
    return LABELS.get(controller, controller)


def response_figure(
    traj: Trajectory,
    spectrum: Spectrum,
    open_traj: Trajectory | None = None,
    open_spectrum: Spectrum | None = None,
    title: str = "",
) -> Figure:
    """The paper's Figures 5-8: hub angle, hub velocity, modal displacement and PSD of the
    tip deflection, with the open-loop run behind the closed-loop one."""
    fig = Figure(figsize=(11, 7.5), layout="constrained")
    axes = fig.subplots(2, 2)
    closed = traj.controller != "open" and open_traj is not None
    ref = {"color": "0.65", "lw": 0.9, "label": "open loop"}
    ax = axes[0, 0]
    if closed:
        ax.plot(open_traj.time, open_traj.theta, **ref)
    ax.plot(traj.time, traj.theta, lw=1.1, label=label(traj.controller))
    ax.set(xlabel="time (s)", ylabel="hub angle θ (rad)", title="angular position")
    ax = axes[0, 1]
    if closed:
        ax.plot(open_traj.time, open_traj.theta_dot, **ref)
    ax.plot(traj.time, traj.theta_dot, lw=1.1, label=label(traj.controller))
    ax.set(xlabel="time (s)", ylabel="hub velocity θ' (rad/s)", title="hub angular velocity")
    ax = axes[1, 0]
    if closed:
        ax.plot(open_traj.time, open_traj.tip_deflection, **ref)
    ax.plot(traj.time, traj.tip_deflection, lw=1.1, label=f"{label(traj.controller)}: w(L, t)")
    for i in range(traj.n_modes):
        ax.plot(traj.time, traj.modal[:, i], lw=0.8, ls="--", label=f"q{i + 1}")
    ax.set(
        xlabel="time (s)",
        ylabel="displacement (m)",
        title="modal displacement (tip deflection w(L) and q_i)",
    )
    ax = axes[1, 1]
    if closed and open_spectrum is not None:
        ax.semilogy(open_spectrum.frequency, open_spectrum.density, **ref)
    ax.semilogy(spectrum.frequency, spectrum.density, lw=1.1, label=label(traj.controller))
    top = max(
        float(spectrum.density.max()),
        float(open_spectrum.density.max()) if closed and open_spectrum is not None else 0.0,
    )
    ax.set(
        xlabel="frequency (Hz)",
        ylabel="PSD of w(L) (m²/Hz)",
        title="power spectral density",
        xlim=(0, min(150.0, spectrum.frequency[-1])),
        ylim=(top * 1e-12, top * 10),
    )
    for a in axes.flat:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8, loc="best")
    fig.suptitle(title or f"Response of the flexible manipulator: {label(traj.controller)}")
    return fig


def reduction_bar_figure(
    reductions: Mapping[str, Sequence[float]], frequencies_hz: Sequence[float]
) -> Figure:
    """The paper's Figure 9: vibration reduction (dB) per controller at each open-loop mode."""
    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.subplots()
    names = list(reductions)
    width = 0.8 / max(1, len(names))
    x = np.arange(len(frequencies_hz))
    for j, name in enumerate(names):
        values = np.asarray(reductions[name], dtype=float)
        bars = ax.bar(x + (j - (len(names) - 1) / 2) * width, values, width, label=label(name))
        ax.bar_label(bars, fmt="%.1f", fontsize=8)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xticks(x, [f"mode {i + 1}\n{f:.0f} Hz" for i, f in enumerate(frequencies_hz)])
    ax.set(
        ylabel="reduction of the tip-deflection PSD (dB)",
        title="Level of vibration reduction at the open-loop modal peaks",
    )
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend()
    return fig
