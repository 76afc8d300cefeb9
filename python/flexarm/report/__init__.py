"""The report: the paper's figures and tables from this model, side by side with the paper."""

from __future__ import annotations

from flexarm.report.build import write_report

__all__ = ["write_report"]
