"""``flexarm shaper``: design an input shaper and print its impulses and insensitivity band."""

from __future__ import annotations

import argparse

import numpy as np

from flexarm import _core
from flexarm.cli.common import add_scenario_arguments, emit_json, scenario_from_args
from flexarm.exceptions import InvalidParameterError
from flexarm.shaping import SHAPER_KINDS, DigitalShaper, Shaper, model_shaper, shaper, to_dict

HELP = "input shaper (ZV, ZVD, ZVDD, EI, two-hump EI, UM-ZV) for given modes: impulses and band"


def populate_parser(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--kind", required=True, help=f"shaper kind: {', '.join(SHAPER_KINDS)}")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument(
        "--frequency",
        type=float,
        nargs="+",
        metavar="HZ",
        help="natural frequency of each mode to suppress, Hz (several: a convolved shaper)",
    )
    source.add_argument(
        "--model-modes",
        type=int,
        metavar="N",
        help="instead, the first N modes of the scenario's model (frequencies and damping "
        "ratios as `flexarm modes` prints them)",
    )
    parser.add_argument(
        "--damping",
        type=float,
        nargs="+",
        metavar="ZETA",
        help="damping ratio of each --frequency, or one for all (default 0)",
    )
    add_scenario_arguments(parser)
    parser.add_argument(
        "--vtol",
        type=float,
        default=0.05,
        help="tolerable residual vibration: the EI kinds' design level and the level of the "
        "insensitivity band (default 0.05)",
    )
    parser.add_argument(
        "--rate",
        type=float,
        metavar="HZ",
        help="also the digital shaper at this control rate and how far its residual vibration "
        "is from the continuous one's",
    )
    parser.add_argument("--json", action="store_true", help="machine-readable output on stdout")


def _largest_difference(s: Shaper, d: DigitalShaper, grids: list[np.ndarray]) -> float:
    """max |V_digital - V| over the frequency grids (Hz) at each design damping ratio, both
    measured at the end of the digital shaper (Eq. (S4) counts the decay from the last impulse,
    which is up to one sample later in the digital shaper)."""
    largest = 0.0
    for grid in grids:
        for z in s.damping_ratios:
            later = np.exp(-z * 2 * np.pi * grid * (d.duration_s - s.duration_s))
            diff = d.residual_vibration(grid, z) - s.residual_vibration(grid, z) * later
            largest = max(largest, float(np.max(np.abs(diff))))
    return largest


def run(args: argparse.Namespace) -> int:
    if args.model_modes is not None:
        if args.damping is not None:
            raise InvalidParameterError("--damping goes with --frequency, not --model-modes")
        s = model_shaper(
            args.kind, scenario_from_args(args).linearization, args.model_modes, args.vtol
        )
    else:
        s = shaper(args.kind, args.frequency, args.damping or [0.0], args.vtol)
    result = to_dict(s)
    if args.rate is not None:
        d = s.digital(args.rate)
        top = 3.0 * float(np.max(s.frequencies_hz))
        near = [np.linspace(0.5 * f, 1.5 * f, 1001) for f in s.frequencies_hz]
        result["digital"] = {
            "rate_hz": args.rate,
            "weights": d.weights,
            "duration_s": d.duration_s,
            "residual_vibration_at_design": [
                d.residual_vibration(float(f), float(z))
                for f, z in zip(s.frequencies_hz, s.damping_ratios, strict=True)
            ],
            # what the split avoids: each impulse moved to the nearest sample instead
            "residual_vibration_at_design_rounded": [
                _core.residual_vibration(
                    s.amplitudes, np.round(s.times_s * args.rate) / args.rate, float(f), float(z)
                )
                for f, z in zip(s.frequencies_hz, s.damping_ratios, strict=True)
            ],
            "max_residual_vibration_difference": _largest_difference(
                s, d, [np.linspace(0.0, top, 3001)]
            ),
            "max_residual_vibration_difference_near_design": _largest_difference(s, d, near),
        }
    if args.json:
        emit_json(result)
        return 0
    modes = ", ".join(
        f"{f:.4g} Hz (zeta {z:.4g})"
        for f, z in zip(s.frequencies_hz, s.damping_ratios, strict=True)
    )
    print(f"{s.kind} shaper for {modes}: {len(s.amplitudes)} impulses, {s.duration_s:.6g} s")
    print(f"{'impulse':>7} {'time (s)':>12} {'amplitude':>12}")
    for i, (t, a) in enumerate(zip(s.times_s, s.amplitudes, strict=True), start=1):
        print(f"{i:>7} {t:>12.6f} {a:>12.6f}")
    for (low, high), f in zip(result["insensitivity_band_hz"], s.frequencies_hz, strict=True):
        print(
            f"insensitivity band (V <= {args.vtol:g}) around {f:.4g} Hz: "
            f"{low:.4f} .. {high:.4f} Hz (width {high - low:.4f} Hz, {(high - low) / f:.1%})"
        )
    if "digital" in result:
        dig = result["digital"]
        print(
            f"digital at {args.rate:g} Hz: {len(dig['weights'])} samples; V at the design "
            f"frequencies {', '.join(f'{v:.2e}' for v in dig['residual_vibration_at_design'])} "
            "(impulses rounded to samples instead: "
            f"{', '.join(f'{v:.2e}' for v in dig['residual_vibration_at_design_rounded'])}); "
            f"largest |V_digital - V| within 0.5 .. 1.5 f: "
            f"{dig['max_residual_vibration_difference_near_design']:.2e}, up to 3 f: "
            f"{dig['max_residual_vibration_difference']:.2e}"
        )
    return 0
