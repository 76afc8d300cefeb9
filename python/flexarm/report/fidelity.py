"""Report sections on model fidelity (docs/fidelity.md): the AMM against the exact beam, and
RK4 against CVODE and the exact zero-order-hold discretisation."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from flexarm import _core
from flexarm.analysis.fidelity import TIGHT_ATOL, TIGHT_RTOL, ConvergenceStudy, convergence_study
from flexarm.report.context import ReportContext
from flexarm.report.document import FigureBlock, Paragraph, Section, Table
from flexarm.report.figures import label
from flexarm.verification import verify_scenario

__all__ = [
    "convergence_figure",
    "convergence_section",
    "verification_figure",
    "verification_section",
]

#: Number of assumed modes of the convergence study.
N_MAX = 10
#: Modes shown in the convergence table.
TABLE_MODES = 3


def convergence_figure(studies: dict[str, ConvergenceStudy]) -> Figure:
    """|f_AMM - f_exact| / f_exact against the number of assumed modes, one line per mode."""
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    axes = fig.subplots(1, len(studies), squeeze=False)[0]
    for ax, (title, study) in zip(axes, studies.items(), strict=True):
        ns = np.arange(1, study.n_max + 1)
        for mode in range(min(4, study.n_max)):
            errs = [study.relative_errors(n)[mode] for n in ns[mode:]]
            ax.semilogy(
                ns[mode:],
                np.maximum(errs, 1e-16),
                "o-",
                ms=3,
                label=f"mode {mode + 1} ({study.exact_hz[mode]:.2f} Hz exact)",
            )
        ax.set(xlabel="assumed modes n", ylabel="(f_AMM - f_exact) / f_exact", title=title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    return fig


def _percent(e: float) -> str:
    return f"{e:+.2%}" if abs(e) >= 1e-3 else f"{100 * e:+.1e} %"


def _payload_beam(beam: Any) -> tuple[Any, str]:
    """The scenario's beam with its payload if it has one, else with an illustrative payload
    of the beam's own mass."""
    if beam.payload_mass > 0 or beam.payload_inertia > 0:
        return beam, "the scenario's payload"
    loaded = _core.BeamParameters()
    for key in ("length", "width", "thickness", "youngs_modulus", "density", "hub_inertia"):
        setattr(loaded, key, getattr(beam, key))
    loaded.payload_mass = beam.beam_mass
    return loaded, f"an illustrative tip mass equal to the beam's mass ({beam.beam_mass:.4g} kg)"


def convergence_section(ctx: ReportContext) -> Section:
    beam = ctx.scenario.model.beam
    bare = _core.BeamParameters()
    for key in ("length", "width", "thickness", "youngs_modulus", "density", "hub_inertia"):
        setattr(bare, key, getattr(beam, key))
    loaded, payload_text = _payload_beam(beam)
    studies = {
        "no payload": convergence_study(bare, N_MAX),
        "with payload": convergence_study(loaded, N_MAX),
    }
    rows = []
    for case, study in studies.items():
        rows.append([case, "exact", *[f"{f:.3f}" for f in study.exact_hz[:TABLE_MODES]]])
        for n in (1, 2, 3, 4, 6, 10):
            freqs = study.amm_hz[n - 1][:TABLE_MODES]
            errs = study.relative_errors(n)[:TABLE_MODES]
            cells = [f"{f:.3f} ({_percent(e)})" for f, e in zip(freqs, errs, strict=True)]
            rows.append([case, f"AMM n = {n}", *cells, *["-"] * (TABLE_MODES - len(cells))])
    paper = studies["no payload"]
    e2 = paper.relative_errors(2)
    n_good = next((n for n in range(2, N_MAX + 1) if abs(paper.relative_errors(n)[1]) < 2e-3), None)
    good = (
        f"{n_good} modes bring the second within 0.2 %"
        if n_good is not None
        else f"even {N_MAX} modes leave the second above 0.2 %"
    )
    text = (
        f"The paper's 2-mode model gets the first mode right to {e2[0]:+.2%} "
        f"({paper.amm_hz[1][0]:.2f} Hz against {paper.exact_hz[0]:.2f} Hz exact) and the "
        f"second to {e2[1]:+.1%} ({paper.amm_hz[1][1]:.2f} Hz against "
        f"{paper.exact_hz[1]:.2f} Hz); {good}. The paper reports 16 and 55 Hz for its first "
        f"two modes: the exact beam of this scenario has {paper.exact_hz[0]:.2f} and "
        f"{paper.exact_hz[1]:.2f} Hz, so that difference is not the truncation to 2 modes "
        "(it is in the paper's parameters or its reading of the PSD, which we cannot tell)."
    )
    return Section(
        "convergence",
        "Model fidelity: assumed modes against the exact beam",
        [
            Paragraph(
                "Exact natural frequencies of the Euler-Bernoulli beam clamped to the hub, "
                "which is free to rotate, with the tip payload (the roots of the 4 × 4 "
                "boundary-condition determinant, docs/fidelity.md), against the AMM with "
                f"n = 1..{N_MAX} clamped-free modes. The AMM is a Rayleigh-Ritz method on "
                "nested subspaces, so its frequencies approach the exact ones from above and "
                f"monotonically. 'With payload' is {payload_text}."
            ),
            Paragraph(text),
            Table(["case", "model", *[f"mode {i + 1} (Hz)" for i in range(TABLE_MODES)]], rows),
            FigureBlock(
                "fidelity_convergence.png",
                convergence_figure(studies),
                "Relative error of the AMM frequencies against the exact beam.",
            ),
        ],
        {"convergence": {case: study.to_json() for case, study in studies.items()}},
    )


def verification_figure(results: dict[str, dict[str, Any]]) -> Figure:
    """Error over time of RK4 and CVODE against the exact discretisation, per controller."""
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    ax = fig.subplots()
    for i, (name, r) in enumerate(results.items()):
        hist = r["history"]
        color = f"C{i}"
        if "rk4_vs_exact" in hist:
            ax.semilogy(
                hist["time"][1:],
                np.maximum(hist["rk4_vs_exact"][1:], 1e-17),
                color=color,
                lw=1.0,
                label=f"{label(name)}: RK4",
            )
        if "cvode_vs_exact" in hist:
            ax.semilogy(
                hist["time"][1:],
                np.maximum(hist["cvode_vs_exact"][1:], 1e-17),
                color=color,
                lw=0.8,
                ls=":",
                label=f"{label(name)}: CVODE",
            )
    ax.set(
        xlabel="time (s)",
        ylabel="|y - y_exact| / peak |y_exact|",
        title="integrator error against the exact zero-order-hold discretisation",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    return fig


def verification_section(ctx: ReportContext) -> Section:
    s = ctx.scenario
    nonlinear = not s.plant_model.is_linear
    if nonlinear:  # the exact zero-order hold exists for the linear model only
        s = s.with_overrides({"model.kind": "linear", "model.gravity": 0.0})
    results = verify_scenario(s, list(ctx.trajectories), history=True)
    rows = []
    for name, r in results.items():

        def cell(key: str, r: dict[str, Any] = r) -> str:
            v = r[key]
            return "-" if v is None else f"{v:.2e}"

        rows.append(
            [
                label(name),
                cell("rk4_vs_cvode_worst"),
                cell("rk4_vs_exact_worst"),
                cell("cvode_vs_exact_worst"),
                "-" if r["rk4_order"] is None else f"{r['rk4_order']:.2f}",
                f"{r['rk4_estimate']:.2e}",
            ]
        )
    blocks: list = [
        Paragraph(
            f"Each run integrated three ways over {s.duration_s:g} s: RK4 at the scenario's "
            f"{s.rate_hz:g} Hz with {s.substeps} step(s) per period (what the report uses), "
            f"SUNDIALS CVODE (BDF, rtol {TIGHT_RTOL:g}, atol {TIGHT_ATOL:g}, restarted at every "
            "control instant so that the held control is integrated exactly) and the exact "
            "zero-order-hold discretisation x+ = e^(AT) x + (∫₀ᵀ e^(As) ds) B u (matrix "
            "exponential). Errors are the largest difference over time relative to the "
            "signal's peak, worst of hub angle, hub velocity, tip deflection and tip "
            "displacement. 'RK4 order' is log2 of the ratio of RK4's error with 1 and 2 × the "
            "substeps; N(ωh)⁵/120 is the phase-error estimate for the fastest mode after N "
            "steps (an upper estimate: it ignores damping and the mode's share of the signal). "
            "`python -m flexarm verify` prints the same table."
            + (
                " The scenario's plant is the nonlinear model, which has no exact map: the "
                "table is for the linear model of the same arm (the nonlinear plant's RK4 and "
                "CVODE are checked by energy and momentum, docs/nonlinear.md)."
                if nonlinear
                else ""
            )
        ),
        Table(
            [
                "controller",
                "RK4 - CVODE",
                "RK4 - exact",
                "CVODE - exact",
                "RK4 order",
                "N(ωh)⁵/120",
            ],
            rows,
        ),
    ]
    if not _core.HAS_CVODE:
        blocks.append(
            Paragraph(
                "**CVODE is not available in this build** (flexarm was built "
                "without SUNDIALS); only RK4 against the exact map is shown."
            )
        )
    refused = [f"{label(n)}: {r['rk4_refused']}" for n, r in results.items() if r["rk4_refused"]]
    if refused:
        blocks.append(Paragraph("RK4 refused: " + " ".join(refused)))
    ran = {n: r for n, r in results.items() if r["rk4_vs_exact_worst"] is not None}
    orders = [r["rk4_order"] for r in ran.values() if r["rk4_order"] is not None]
    if ran:
        worst_name = max(ran, key=lambda n: ran[n]["rk4_vs_exact_worst"])
        text = (
            f"RK4 at this rate is within {ran[worst_name]['rk4_vs_exact_worst']:.1e} of the "
            f"exact sampled-data solution at worst ({label(worst_name)}); its error grows with "
            "time as the phase of the flexible modes drifts by (ωh)⁵/120 per step"
            + (
                f", and the measured order is {min(orders):.2f} to {max(orders):.2f} (16-fold "
                "less error per halving of the step for order 4)."
                if orders
                else "."
            )
        )
    else:
        text = "RK4 was refused for every run at this rate (see above)."
    cvode_worst = [
        r["cvode_vs_exact_worst"] for r in results.values() if r["cvode_vs_exact_worst"] is not None
    ]
    if cvode_worst:
        text += (
            f" CVODE and the exact map agree to {max(cvode_worst):.1e} (the tolerance "
            f"accumulated over {math.floor(s.duration_s * s.rate_hz + 0.5)} restarts): two "
            "independent "
            "methods, which checks both."
        )
    blocks.append(Paragraph(text))
    blocks.append(
        FigureBlock(
            "fidelity_integrators.png",
            verification_figure(results),
            "Integrator error over time (RK4 solid, CVODE dotted).",
        )
    )
    metrics = {name: {k: v for k, v in r.items() if k != "history"} for name, r in results.items()}
    return Section(
        "verification", "Verification of the integrators", blocks, {"verification": metrics}
    )
