"""The study's HTML summary (report-style: python/flexarm/report/document.py): the summary
tables, histograms of the metrics and the probability of stability over two parameters."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from flexarm.report.document import Figure, FigureBlock, Paragraph, Section, Table
from flexarm.study.spec import METRICS, StudySpec

__all__ = ["summary_sections"]

#: Bins per axis of the probability-of-stability map when the study has no 2-D grid.
MAP_BINS = 8


def _histograms(spec: StudySpec, table: Mapping[str, np.ndarray]) -> Figure:
    fig = Figure(figsize=(10, 6), layout="constrained")
    axes = fig.subplots(2, 3).ravel()
    for ax, (metric, unit) in zip(axes, METRICS.items(), strict=False):
        for name in spec.controllers:
            rows = (table["controller"] == name) & table["stable"]
            v = table[metric][rows]
            v = v[np.isfinite(v)]
            if v.size:
                ax.hist(v, bins=30, alpha=0.5, label=name)
        ax.set_xlabel(f"{metric} ({unit})")
        ax.set_ylabel("stable runs")
    if axes[0].get_legend_handles_labels()[0]:  # no finite metric of any controller: none
        axes[0].legend()
    axes[-1].set_axis_off()
    return fig


def _axes_of_map(spec: StudySpec) -> tuple[str, str] | None:
    if len(spec.grid) >= 2:
        return tuple(list(spec.grid)[:2])  # type: ignore[return-value]
    if len(spec.parameters) >= 2:
        return spec.parameters[0], spec.parameters[1]
    return None


def _edges(values: np.ndarray, key: str, spec: StudySpec) -> np.ndarray:
    if key in spec.grid:  # one cell per grid value
        g = np.asarray(spec.grid[key])
        # in halves: a grid may span the doubles (1e308 to -1e308) without overflowing
        mid = g[1:] / 2 + g[:-1] / 2 if g.size > 1 else np.array([])
        first, last = float(g[0]), float(g[-1])  # Python floats: inf, not a warning
        half = (last / 2 - first / 2) / max(g.size - 1, 1) or 0.5
        big = float(np.finfo(float).max)
        ends = [max(min(first - half, big), -big), max(min(last + half, big), -big)]
        return np.concatenate([[ends[0]], mid, [ends[1]]])
    lo, hi = float(values.min()), float(values.max())
    return np.linspace(lo, hi if hi > lo else lo + 1.0, MAP_BINS + 1)


def _probability_map(
    spec: StudySpec, table: Mapping[str, np.ndarray], x: str, y: str, column: str, label: str
) -> Figure:
    """The fraction of runs with ``column`` true per cell of (x, y), one panel per controller."""
    fig = Figure(figsize=(4.2 * len(spec.controllers), 3.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(spec.controllers)))
    ex, ey = _edges(table[x], x, spec), _edges(table[y], y, spec)
    image = None
    for ax, name in zip(axes, spec.controllers, strict=True):
        rows = table["controller"] == name
        total, _, _ = np.histogram2d(table[x][rows], table[y][rows], [ex, ey])
        hit = rows & table[column]
        stable, _, _ = np.histogram2d(table[x][hit], table[y][hit], [ex, ey])
        with np.errstate(invalid="ignore", divide="ignore"):
            p = np.where(total > 0, stable / total, np.nan)
        image = ax.pcolormesh(ex, ey, p.T, vmin=0.0, vmax=1.0, cmap="RdYlGn")
        ax.set_title(name)
        ax.set_xlabel(x)
        ax.set_ylabel(y)
    assert image is not None
    fig.colorbar(image, ax=list(axes), label=label)
    return fig


def _fmt(value: float) -> str:
    return (
        "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.4g}"
    )


def summary_sections(
    spec: StudySpec, table: Mapping[str, np.ndarray], summary: Mapping[str, Any]
) -> list[Section]:
    """The sections of the summary page."""
    per = summary["controllers"]
    target = ", ".join(f"{k} <= {v:g}" for k, v in spec.target.items()) or "stable"
    overview = Section("overview", "Probability of stability and of meeting the target")
    overview.blocks.append(
        Paragraph(
            f"{spec.size} runs: {len(spec.controllers)} controllers x {spec.grid_points} grid "
            f"points x {spec.samples} samples (seed {spec.seed}). A run is stable when it "
            "completed and its tip deflection's largest deviation from its steady state is "
            f"smaller in the second half of the run than in the first; the target is: {target}."
        )
    )
    overview.blocks.append(
        Table(
            ["controller", "runs", "failed", "P(stable)", "P(target)"],
            [[n, e["runs"], e["failed"], e["p_stable"], e["p_target"]] for n, e in per.items()],
        )
    )
    metrics = Section("metrics", "Metrics of the stable runs")
    metrics.blocks.append(
        Table(
            ["controller", "metric", "unit", "p5", "p50", "p95", "max"],
            [
                [n, m, s["unit"], _fmt(s["p5"]), _fmt(s["p50"]), _fmt(s["p95"]), _fmt(s["max"])]
                for n, e in per.items()
                for m, s in e["metrics"].items()
            ],
        )
    )
    metrics.blocks.append(
        FigureBlock(
            "histograms.png",
            _histograms(spec, table),
            "Histograms of the metrics of the stable runs, per controller.",
        )
    )
    sections = [overview, metrics]
    axes = _axes_of_map(spec)
    if axes is not None:
        chart = Section("stability_map", "Probability of stability over two parameters")
        for column, label, what in (
            ("stable", "P(stable)", "stable runs"),
            ("meets_target", "P(target)", "runs that meet the target"),
        ):
            chart.blocks.append(
                FigureBlock(
                    f"{column}_map.png",
                    _probability_map(spec, table, *axes, column, label),
                    f"Fraction of {what} per cell of {axes[0]} x {axes[1]} (white: no run).",
                )
            )
        sections.append(chart)
    sensitivity = Section("sensitivity", "Which parameters matter")
    sensitivity.blocks.append(
        Paragraph(
            "Spearman's rank correlation of each parameter with stability (all runs) and with "
            "each metric (stable runs); parameters ranked by the largest |rho|."
        )
    )
    sensitivity.blocks.append(
        Table(
            ["controller", "parameter", "max |rho|", "strongest on", "rho(stable)"],
            [
                [
                    n,
                    s["parameter"],
                    _fmt(s["max_abs_rho"]),
                    s["strongest_on"] or "-",
                    _fmt(s["rho"]["stable"]),
                ]
                for n, e in per.items()
                for s in e["sensitivity"]
            ],
        )
    )
    worst = Section("worst", "Worst cases")
    rows = []
    for n, e in per.items():
        for m in ("residual", "tip_peak", "settling_time_s"):
            for w in e["worst"][m][:1]:
                params = ", ".join(f"{k} = {w[k]:.4g}" for k in spec.parameters)
                rows.append([n, m, w["run_id"], _fmt(w[m]), params])
        if e["worst"]["unstable"]:
            rows.append([n, "unstable", ", ".join(map(str, e["worst"]["unstable"])), "-", ""])
    worst.blocks.append(Table(["controller", "metric", "run", "value", "parameters"], rows))
    sensitivity_and_worst = [sensitivity, worst]
    return sections + sensitivity_and_worst
