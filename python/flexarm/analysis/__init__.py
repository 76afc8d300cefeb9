"""Analysis of simulated trajectories: power spectra and performance metrics."""

from __future__ import annotations

from flexarm.analysis.maneuver import ManeuverMetrics, maneuver_metrics
from flexarm.analysis.metrics import SettlingResult, settling, trajectory_metrics
from flexarm.analysis.psd import Spectrum, psd, psd_at, psd_peaks, reduction_db

__all__ = [
    "ManeuverMetrics",
    "SettlingResult",
    "Spectrum",
    "maneuver_metrics",
    "psd",
    "psd_at",
    "psd_peaks",
    "reduction_db",
    "settling",
    "trajectory_metrics",
]
