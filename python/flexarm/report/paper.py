"""The table "paper vs. this model": every quantitative claim of the paper
(:mod:`flexarm.paper_claims`) judged on the scenario as given, with how it is judged and what
the other readings of the paper's open choices give (the readings study)."""

from __future__ import annotations

from typing import Any

from flexarm.paper_claims import CLAIMS, RELATIVE_TOLERANCE
from flexarm.report.context import ReportContext
from flexarm.report.document import Paragraph, Section, Table
from flexarm.report.readings import claim_spread

__all__ = ["NOT_ASSESSED", "RELATIVE_TOLERANCE", "paper_comparison", "paper_section"]

#: The verdict of a claim this run cannot decide (e.g. a settling ratio when the open loop has
#: not settled): the row stays in the table with the reason.
NOT_ASSESSED = "cannot be assessed"


def paper_comparison(ctx: ReportContext) -> list[dict[str, Any]]:
    """Each claim: claim, paper value, model value, verdict, interpretation, other readings."""
    study = ctx.readings
    rows = []
    for c in CLAIMS:
        v = study.base.verdicts[c.key]
        rows.append(
            {
                "key": c.key,
                "claim": c.text,
                "paper": c.paper,
                "model": v.value,
                "verdict": v.word,
                "counted": c.counted,
                "interpretation": c.how,
                "other_readings": claim_spread(study, c.key),
            }
        )
    return rows


def paper_section(ctx: ReportContext) -> Section:
    rows = paper_comparison(ctx)
    counted = [r for r in rows if r["counted"]]
    agree = sum(r["verdict"] == "agree" for r in counted)
    unknown = sum(r["verdict"] == NOT_ASSESSED for r in counted)
    blocks = [
        Paragraph(
            "Each quantitative claim of the paper, its value, this model's value under the "
            "scenario's reading and how it is judged; numbers agree when within "
            f"{RELATIVE_TOLERANCE:.0%} (the paper's values are rounded or read off its "
            "figures). Nothing in the model was tuned to match. The last column says what the "
            "other readings of the paper's open choices give (section 'Which reading of the "
            f"paper?'). {agree} of {len(counted)} claims agree, **{len(counted) - agree - unknown}"
            f" disagree**"
            + (f", {unknown} cannot be assessed from this run." if unknown else ".")
            + " Rows marked * judge a claim with the LQR gain designed on this model instead of "
            "the printed one; they are not counted."
        ),
        Table(
            ["claim", "paper", "this model", "verdict", "interpretation", "other readings"],
            [
                [
                    r["claim"] + ("" if r["counted"] else " *"),
                    r["paper"],
                    r["model"],
                    r["verdict"],
                    r["interpretation"],
                    r["other_readings"],
                ]
                for r in rows
            ],
        ),
    ]
    return Section("paper", "Paper vs. this model", blocks, {"paper_comparison": rows})
