"""The nonlinear plant against the linear fast path, in the same process.

The paper's scenario (its DFS run, 2 s at 1 kHz, RK4, 1 step per period) from Python through
``_core.simulate``: on the linear model (the precomputed step map) and on the nonlinear model
(``model.kind = "nonlinear"``: stage-by-stage RK4 on the fixed-size right-hand side, four
evaluations per step), for 2 and 10 modes; then the same nonlinear run on the full path (a
reference given: dynamic sizes) and a 180-degree cycloidal slew with PD. Median times and the
ratio to the linear run. Run: python bench/bench_nonlinear.py
"""

from __future__ import annotations

import argparse

from timing import median_time

from flexarm import _core
from flexarm.config import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    print("nonlinear plant: the paper's DFS scenario, 2 s at 1 kHz, RK4 (median of repeated runs)")
    for n_modes, substeps in ((2, 1), (10, 2)):
        s = load_scenario(overrides={"model.n_modes": n_modes, "simulation.substeps": substeps})
        nl = s.with_overrides({"model.kind": "nonlinear"})
        dfs = s.tables.controllers["dfs"]
        law = _core.DelayedFeedbackController(dfs.k, round(dfs.tau_s * s.rate_hz))
        x0 = s.initial_state
        opts = s.tables.simulation.options()
        zero = {"reference": [0.0] * (round(s.duration_s * s.rate_hz) + 1)}
        slew = s.with_overrides(
            {
                "model.kind": "nonlinear",
                "reference.kind": "cycloidal",
                "reference.angle": 3.141592653589793,
                "reference.duration_s": 1.0,
            }
        )
        pd = _core.PdController(1.2, 0.8)
        candidates = {
            "linear (step map, fast path)": lambda: _core.simulate(s.plant, law, x0, **opts),
            "nonlinear (RK4, fast path)": lambda: _core.simulate(nl.plant, law, x0, **opts),
            "nonlinear, full path (reference)": lambda: _core.simulate(
                nl.plant, law, x0, **opts, **zero
            ),
            "nonlinear, 180 deg slew with PD": lambda: _core.simulate(
                slew.plant, pd, slew.initial_state, **opts, **slew.signals
            ),
        }
        print(f"\n{n_modes} modes ({s.model.n_states} states), {substeps} RK4 step(s) per period:")
        base = None
        for name, fn in candidates.items():
            t = median_time(fn, args.repeats, warm_up=True)
            base = base or t
            print(f"  {name:34s} {t * 1e6:10.1f} us   x{t / base:6.2f}")


if __name__ == "__main__":
    main()
