"""``flexarm modes``: natural frequencies and the matrices of the model."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from flexarm import _core
from flexarm.cli.common import add_scenario_arguments, emit_json, scenario_from_args
from flexarm.exceptions import InvalidParameterError

HELP = "natural frequencies (Hz) of the AMM model and its M, K, D matrices"


def populate_parser(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    parser.add_argument(
        "--exact",
        action="store_true",
        help="also the exact Euler-Bernoulli frequencies of the hub-beam-payload system and the "
        "AMM's relative errors (docs/fidelity.md)",
    )
    parser.add_argument(
        "--spin-rate",
        type=float,
        metavar="OMEGA",
        help="also the frequencies (Hz) of the flexible modes with the hub driven at OMEGA rad/s: "
        "the nonlinear model's centrifugal stiffening and in-plane softening (docs/theory.md, "
        "Sec. 6.10)",
    )
    parser.add_argument("--json", action="store_true", help="machine-readable output on stdout")


def _plant_modes(scenario: Any, args: argparse.Namespace) -> int:
    """A plant given by matrices: its flexible modes from the eigenvalues of A."""
    if args.exact or args.spin_rate is not None:
        scenario.model  # noqa: B018 - the ScenarioError that says the beam is needed
    lin = scenario.linearization
    freqs = lin.natural_frequencies / (2 * math.pi)
    if args.json:
        emit_json(
            {
                "frequencies_hz": freqs,
                "damping_ratios": lin.damping_ratios,
                "plant": scenario.plant_model.description,
                "scenario": scenario.to_json(),
            }
        )
        return 0
    print(f"{scenario.plant_model.description}: {lin.n_flexible_modes} oscillatory modes of A")
    print(f"{'mode':>4} {'frequency (Hz)':>15} {'(rad/s)':>10} {'damping ratio':>14}")
    for i, (f, z) in enumerate(zip(freqs, lin.damping_ratios, strict=True), start=1):
        print(f"{i:>4} {f:>15.4f} {2 * math.pi * f:>10.2f} {z:>14.4f}")
    return 0


def run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    if scenario.plant_model.amm is None:
        return _plant_modes(scenario, args)
    model = scenario.model
    freqs = model.natural_frequencies / (2 * math.pi)
    result = {
        "frequencies_hz": freqs,
        "damping_ratios": model.damping_ratios,
        "M": model.mass,
        "K": model.stiffness,
        "D": model.damping,
        "scenario": scenario.to_json(),
    }
    exact = None
    if args.exact:
        exact = np.asarray(_core.exact_frequencies(model.beam, model.n_modes)) / (2 * math.pi)
        result["exact_frequencies_hz"] = exact
        result["relative_errors"] = (freqs - exact) / exact
    spin = None
    if args.spin_rate is not None:
        if not math.isfinite(args.spin_rate):
            raise InvalidParameterError(
                f"--spin-rate must be a finite rate in rad/s, got {args.spin_rate}"
            )
        nonlinear = _core.NonlinearModel.from_linear(model)
        spin = np.asarray(nonlinear.spin_frequencies(args.spin_rate)) / (2 * math.pi)
        result["spin_rate_rad_s"] = args.spin_rate
        result["spin_frequencies_hz"] = spin
    if args.json:
        emit_json(result)
        return 0
    print(
        f"AMM model: {model.n_modes} clamped-free modes, {model.normalization} normalisation, "
        f"Rayleigh alpha = {model.rayleigh_alpha:.4g} 1/s, beta = {model.rayleigh_beta:.4g} s"
    )
    exact_head = f" {'exact (Hz)':>12} {'AMM error':>10}" if exact is not None else ""
    print(f"{'mode':>4} {'frequency (Hz)':>15} {'(rad/s)':>10} {'damping ratio':>14}{exact_head}")
    for i, (f, z) in enumerate(zip(freqs, model.damping_ratios, strict=True), start=1):
        row = f"{i:>4} {f:>15.4f} {2 * math.pi * f:>10.2f} {z:>14.4f}"
        if exact is not None:
            row += f" {exact[i - 1]:>12.4f} {(f - exact[i - 1]) / exact[i - 1]:>+10.2e}"
        print(row)
    if exact is not None:
        print(
            "exact: Euler-Bernoulli beam on the free hub with the tip payload; the AMM "
            "(Rayleigh-Ritz) converges to it from above as modes are added"
        )
    if spin is not None:
        print(
            f"\nhub driven at {args.spin_rate:g} rad/s (nonlinear model, in-plane bending; the "
            "driven hub clamps the beam, so at 0 rad/s these are the cantilever's frequencies, "
            "not the free hub's above):"
        )
        for i, f in enumerate(spin, start=1):
            print(f"{i:>4} {f:>15.4f} Hz")
    with np.printoptions(precision=6, suppress=False, linewidth=100):
        for name, matrix in (
            ("M (kg m^2, kg m, kg)", model.mass),
            ("K (N m / unit)", model.stiffness),
            ("D", model.damping),
        ):
            print(f"\n{name}:\n{matrix}")
    return 0
