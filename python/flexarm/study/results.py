"""A study's results: the table of runs (one row per run) and its summary (probabilities,
percentiles, worst cases, a sensitivity ranking), and how they are written."""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

from flexarm.exceptions import FlexarmError
from flexarm.io import atomic_write, atomic_write_bytes
from flexarm.study.runner import STATUS
from flexarm.study.spec import METRICS, StudySpec

__all__ = ["PERCENTILES", "TABLE_FORMATS", "run_table", "summarize", "write_table"]

PERCENTILES = (5, 50, 95)
TABLE_FORMATS = ("parquet", "csv")
#: Worst runs listed per controller and metric.
WORST = 3


def run_table(spec: StudySpec, metrics: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """One column per field, one row per run: run_id, controller, the parameters, status,
    stable, meets_target, the metrics, error."""
    controller, values = spec.runs()
    table: dict[str, np.ndarray] = {
        "run_id": metrics["run_id"],
        "controller": np.array(spec.controllers, dtype=object)[controller],
    }
    for j, key in enumerate(spec.parameters):
        table[key] = values[:, j]
    table["status"] = np.array(STATUS, dtype=object)[metrics["status"]]
    table["stable"] = metrics["stable"]
    table["meets_target"] = meets_target(spec, metrics)
    for m in METRICS:
        table[m] = metrics[m]
    table["error"] = metrics["error"]
    return table


def meets_target(spec: StudySpec, metrics: Mapping[str, np.ndarray]) -> np.ndarray:
    """Stable and every metric of the target at or below its limit (a NaN metric, e.g. a
    settling time of a run that did not settle, fails)."""
    ok = np.asarray(metrics["stable"], dtype=bool).copy()
    for key, limit in spec.target.items():
        with np.errstate(invalid="ignore"):
            ok &= np.asarray(metrics[key]) <= limit
    return ok


def _spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation (ties get their mean rank); NaN for a constant input."""
    from scipy.stats import rankdata

    if len(x) < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return math.nan
    return float(np.corrcoef(rankdata(x), rankdata(y))[0, 1])


def summarize(spec: StudySpec, table: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """Per controller: runs, P(stable), P(target), each metric's percentiles over its stable
    runs, the worst runs, and the parameters ranked by their largest |Spearman rho| with a
    metric or with stability."""
    out: dict[str, Any] = {
        "runs": spec.size,
        "samples": spec.samples,
        "seed": spec.seed,
        "grid_points": spec.grid_points,
        "parameters": spec.parameters,
        "target": spec.target,
        "controllers": {},
    }
    for name in spec.controllers:
        rows = table["controller"] == name
        stable = table["stable"][rows]
        n = int(rows.sum())
        entry: dict[str, Any] = {
            "runs": n,
            "failed": int(np.sum(table["status"][rows] != "ok")),
            "p_stable": float(stable.mean()) if n else math.nan,
            "p_target": float(table["meets_target"][rows].mean()) if n else math.nan,
            "metrics": {},
            "worst": {},
            "sensitivity": [],
        }
        for m, unit in METRICS.items():
            v = table[m][rows][stable]
            v = v[np.isfinite(v)]
            entry["metrics"][m] = {
                "unit": unit,
                "runs": int(v.size),
                **{
                    f"p{p}": float(np.percentile(v, p)) if v.size else math.nan for p in PERCENTILES
                },
                "max": float(v.max()) if v.size else math.nan,
            }
            ids = table["run_id"][rows][stable]
            values = table[m][rows][stable]
            order = np.argsort(np.where(np.isnan(values), np.inf, values))[::-1][:WORST]
            entry["worst"][m] = [
                {
                    "run_id": int(ids[i]),
                    m: float(values[i]),
                    **{k: float(table[k][rows][stable][i]) for k in spec.parameters},
                }
                for i in order
            ]
        unstable = table["run_id"][rows][~stable][:WORST]
        entry["worst"]["unstable"] = [int(i) for i in unstable]
        for key in spec.parameters:
            x = table[key][rows]
            rhos = {"stable": _spearman(x, stable.astype(float))}
            for m in METRICS:
                y = table[m][rows]
                keep = stable & np.isfinite(y)
                rhos[m] = _spearman(x[keep], y[keep])
            finite = {k: abs(r) for k, r in rhos.items() if not math.isnan(r)}
            top = max(finite, key=finite.__getitem__) if finite else None
            entry["sensitivity"].append(
                {
                    "parameter": key,
                    "rho": rhos,
                    "max_abs_rho": finite.get(top, math.nan) if top else math.nan,
                    "strongest_on": top,
                }
            )
        entry["sensitivity"].sort(
            key=lambda s: -1.0 if math.isnan(s["max_abs_rho"]) else -s["max_abs_rho"]
        )
        out["controllers"][name] = entry
    return out


def write_table(table: Mapping[str, np.ndarray], path: Path, fmt: str) -> None:
    """The table as Parquet (needs pyarrow: ``pip install 'flexarm[dask]'``) or CSV."""
    if fmt == "parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise FlexarmError(
                "writing Parquet needs pyarrow (pip install 'flexarm[dask]'); or --table csv"
            ) from None
        import io

        columns = {k: (v.tolist() if v.dtype == object else v) for k, v in table.items()}
        buffer = io.BytesIO()
        pq.write_table(pa.table(columns), buffer)
        atomic_write_bytes(path, buffer.getvalue())
        return

    def write(stream: IO[str]) -> None:
        writer = csv.writer(stream)
        writer.writerow(list(table))
        for row in zip(*(v.tolist() for v in table.values()), strict=True):
            writer.writerow(
                ["" if v is None else (repr(v) if isinstance(v, float) else v) for v in row]
            )

    atomic_write(path, write)
