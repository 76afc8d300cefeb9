"""What every report section is built from: the scenario and the paper's four runs."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexarm.analysis import Spectrum, psd, psd_peaks, trajectory_metrics
from flexarm.config import Scenario
from flexarm.simulation import Trajectory, run_many

__all__ = ["PAPER_CONTROLLERS", "ReportContext", "build_context"]

#: The paper's four scenarios (Figures 5-8), in its order.
PAPER_CONTROLLERS = ("open", "dfs", "lqr-paper", "pd")


@dataclass
class ReportContext:
    scenario: Scenario
    trajectories: dict[str, Trajectory]
    spectra: dict[str, Spectrum]
    metrics: dict[str, dict[str, Any]]
    open_loop_peaks_hz: np.ndarray
    progress: Callable[[str], None] = field(default=lambda message: None)

    @property
    def closed_loop(self) -> list[str]:
        return [name for name in self.trajectories if name != "open"]


def build_context(
    scenario: Scenario,
    controllers: tuple[str, ...] = PAPER_CONTROLLERS,
    progress: Callable[[str], None] = lambda message: None,
) -> ReportContext:
    """Simulate each controller and compute its spectrum and metrics."""
    analysis = scenario.section("analysis")
    spectra: dict[str, Spectrum] = {}
    progress(f"  simulating {', '.join(controllers)} (one C++ batch)")
    trajectories = run_many(scenario, controllers)
    for name in controllers:
        spectra[name] = psd(
            trajectories[name].tip_deflection,
            scenario.rate_hz,
            analysis["psd_segment_s"],
            analysis["psd_overlap"],
        )
    peaks = psd_peaks(spectra["open"], max_peaks=scenario.n_modes)
    metrics = {
        name: trajectory_metrics(
            traj,
            analysis,
            None if name == "open" else spectra["open"],
            None if name == "open" else peaks,
        )
        for name, traj in trajectories.items()
    }
    return ReportContext(scenario, trajectories, spectra, metrics, peaks, progress)
