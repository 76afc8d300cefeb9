"""The paper's quantitative claims, each judged on one reading's results
(:class:`flexarm.readings.ReadingResult`): the rows of the report's table "Paper vs. this
model" and the columns of the readings study.

A claim is reproduced (``ok`` True) when the model's number is within
:data:`RELATIVE_TOLERANCE` of the paper's (its values are read off plots or rounded), or the
stated property holds; ``ok`` is None when the run cannot decide it (the reason is in the
value). Claims that are not the paper's own but another view of one (the ranking with the
designed LQR gain) have ``counted`` False: they are shown, not counted.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from flexarm.readings import ReadingResult

__all__ = ["CLAIMS", "RELATIVE_TOLERANCE", "Claim", "Verdict", "judge"]

#: A number agrees with the paper's when within this relative difference.
RELATIVE_TOLERANCE = 0.10
#: A PSD reduction above this counts as a reduction, dB.
REDUCTION_DB = 3.0
#: The paper's closed-loop settling time (Sec. 5), s.
CLOSED_LOOP_SETTLING_S = 0.25
#: The paper's labels of its loops, in its ranking (Fig. 9): DFS > PD > LQR.
PAPER_RANKING = ("dfs", "pd", "lqr-paper")
_NAMES = {"dfs": "DFS", "pd": "PD", "lqr-paper": "LQR", "lqr": "LQR (designed)", "open": "open"}


@dataclass(frozen=True)
class Verdict:
    """``ok``: reproduced (True), not (False), cannot be assessed (None). ``value``: the
    model's value as text; ``number``: one number of it, for ranges across readings."""

    ok: bool | None
    value: str
    number: float | None = None

    @property
    def mark(self) -> str:
        return "?" if self.ok is None else ("Y" if self.ok else "-")

    @property
    def word(self) -> str:
        return "cannot be assessed" if self.ok is None else ("agree" if self.ok else "disagree")

    def to_dict(self) -> dict[str, Any]:
        return {"ok": self.ok, "value": self.value, "number": self.number}


@dataclass(frozen=True)
class Claim:
    """One quantitative claim of the paper: ``short`` is its column name in the readings
    table, ``how`` says how it is judged."""

    key: str
    short: str
    text: str
    paper: str
    how: str
    judge: Callable[[ReadingResult], Verdict]
    counted: bool = True
    #: The unit of the verdict's ``number`` (with its leading space).
    unit: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "short": self.short,
            "claim": self.text,
            "paper": self.paper,
            "how": self.how,
            "counted": self.counted,
        }


def _close(value: float | None, paper: float) -> bool:
    return (
        value is not None
        and math.isfinite(value)
        and abs(value - paper) <= (RELATIVE_TOLERANCE * abs(paper))
    )


def _s(value: float | None) -> str:
    return "not settled" if value is None else f"{value:.3g} s"


def _frequency(i: int, paper: float) -> Callable[[ReadingResult], Verdict]:
    def judge(r: ReadingResult) -> Verdict:
        if i >= len(r.frequencies_hz):
            return Verdict(None, f"the model has {len(r.frequencies_hz)} mode(s)")
        f = r.frequencies_hz[i]
        return Verdict(_close(f, paper), f"{f:.2f} Hz", f)

    return judge


def _open_steady(r: ReadingResult) -> Verdict:
    if r.drift_rate is not None:
        return Verdict(
            False,
            f"none: the free hub drifts at {r.drift_rate:.2g} rad/s (α = 0 and x0 carries "
            f"angular momentum {r.angular_momentum:.2g} kg m²/s)",
        )
    theta = r.theta_inf_open
    return Verdict(_close(theta, 0.014), f"{theta:.3g} rad (closed form)", theta)


def _open_settling(r: ReadingResult) -> Verdict:
    ts = r.runs["open"].settling_s["theta"]
    if r.drift_rate is not None:  # whatever the run's band says over its few seconds
        return Verdict(False, "never: the free hub drifts", None)
    if "ol_ts" in r.inputs:
        return Verdict(None, f"{_s(ts)}; an input of this reading (its damping is derived from it)")
    if ts is None:
        return Verdict(False, f"not settled in the {r.duration_s:g} s run")
    return Verdict(_close(ts, 1.0), _s(ts), ts)


def _open_velocity(r: ReadingResult) -> Verdict:
    lo, hi = r.runs["open"].ranges["theta_dot"]
    return Verdict(_close(lo, -4.0) and _close(hi, 6.0), f"{lo:.3g} to {hi:.3g} rad/s", hi - lo)


def _open_deflection(r: ReadingResult) -> Verdict:
    lo, hi = r.runs["open"].ranges["w"]
    peak = max(abs(lo), abs(hi))
    return Verdict(_close(peak, 0.03), f"{lo:.3g} to {hi:.3g} m", peak)


def _dfs_stable(r: ReadingResult) -> Verdict:
    loop, run = r.loops["dfs"], r.runs["dfs"]
    settles = not run.diverged and run.settling_s["w"] is not None
    return Verdict(
        loop.stable and settles,
        f"continuous {'stable' if loop.continuous_stable else 'unstable'}, sampled radius "
        f"{loop.sampled_radius:.4f}, run {'settles' if settles else 'does not settle'}",
        loop.sampled_radius,
    )


def _paper_gain_stable(r: ReadingResult) -> Verdict:
    loop = r.loops["lqr-paper"]
    return Verdict(
        loop.stable,
        f"continuous {'stable' if loop.continuous_stable else 'unstable'}, sampled radius "
        f"{loop.sampled_radius:.4f}",
        loop.sampled_radius,
    )


def _gain_entries(r: ReadingResult) -> Verdict:
    designed, paper = r.gain_designed, r.gain_paper
    near = np.abs(designed - paper) <= RELATIVE_TOLERANCE * np.abs(paper)
    text = ", ".join(f"{v:.3g}" for v in designed)
    return Verdict(
        bool(near.all()),
        f"{int(near.sum())} of {near.size} within 10 %: [{text}]",
        float(near.sum()),
    )


def _at_zero(name: str) -> Callable[[ReadingResult], Verdict]:
    def judge(r: ReadingResult) -> Verdict:
        run = r.runs[name]
        if run.diverged:
            return Verdict(False, f"diverges (t = {run.diverged_at_s:.3g} s)")
        lo, hi = r.runs["open"].ranges["theta"]
        ok = run.settling_s["theta"] is not None and abs(run.theta_inf) <= 0.02 * max(
            abs(lo), abs(hi)
        )
        return Verdict(ok, f"{run.theta_inf:.2g} rad", run.theta_inf)

    return judge


def _settles_fast(name: str) -> Callable[[ReadingResult], Verdict]:
    def judge(r: ReadingResult) -> Verdict:
        run = r.runs[name]
        if run.diverged:
            return Verdict(False, "diverges")
        ts = run.settling_s
        worst = None if None in ts.values() else max(ts.values())  # type: ignore[type-var]
        return Verdict(
            worst is not None and worst <= CLOSED_LOOP_SETTLING_S * (1 + RELATIVE_TOLERANCE),
            f"θ {_s(ts['theta'])}, θ' {_s(ts['theta_dot'])}, w(L) {_s(ts['w'])}",
            worst,
        )

    return judge


def _fourfold(name: str) -> Callable[[ReadingResult], Verdict]:
    def judge(r: ReadingResult) -> Verdict:
        open_ts = r.runs["open"].settling_s["w"]
        run = r.runs[name]
        if run.diverged:
            return Verdict(False, "diverges")
        ts = run.settling_s["w"]
        if open_ts is None:
            return Verdict(
                None,
                f"cannot be assessed: the open loop has not settled in the {r.duration_s:g} s "
                f"run ({_NAMES[name]} {_s(ts)})",
            )
        if ts is None:
            return Verdict(False, f"{_NAMES[name]} not settled (open loop {_s(open_ts)})")
        ratio = open_ts / ts if ts > 0 else math.inf
        return Verdict(ratio >= 4 * (1 - RELATIVE_TOLERANCE), f"{ratio:.2g}x", ratio)

    return judge


def _unstable(r: ReadingResult, name: str) -> bool:
    """The loop grows: its run diverged, or its analysis says it is unstable (a slowly growing
    run may stay below the divergence bound for the whole run)."""
    return r.runs[name].diverged or not r.loops[name].stable


def _mean_reduction(r: ReadingResult, name: str) -> float:
    return -math.inf if _unstable(r, name) else float(np.mean(r.runs[name].reduction_db))


def _ranking(lqr_name: str) -> Callable[[ReadingResult], Verdict]:
    def judge(r: ReadingResult) -> Verdict:
        if len(r.open_loop_peaks_hz) < 1:
            return Verdict(None, "no open-loop modal peak in the PSD")
        names = ["dfs", "pd", lqr_name]
        order = sorted(names, key=lambda n: -_mean_reduction(r, n))
        text = " > ".join(
            f"{_NAMES[n]} (unstable)"
            if _unstable(r, n)
            else f"{_NAMES[n]} ({_mean_reduction(r, n):.1f} dB)"
            for n in order
        )
        # an unstable loop ranks last, and reduces no vibration: the paper's ranking of three
        # loops that all reduce it is then not reproduced
        return Verdict(order == names and not any(_unstable(r, n) for n in names), text)

    return judge


def _mode_one_only(lqr_name: str) -> Callable[[ReadingResult], Verdict]:
    def judge(r: ReadingResult) -> Verdict:
        run = r.runs[lqr_name]
        if _unstable(r, lqr_name):
            return Verdict(False, "unstable")
        if len(run.reduction_db) < 2:
            return Verdict(None, f"{len(run.reduction_db)} open-loop modal peak(s) found")
        r1, r2 = run.reduction_db[:2]
        return Verdict(
            r1 > REDUCTION_DB and r2 < REDUCTION_DB, f"mode 1: {r1:.1f} dB, mode 2: {r2:.1f} dB"
        )

    return judge


def _pd_smallest(r: ReadingResult) -> Verdict:
    rms = {n: (math.inf if _unstable(r, n) else r.runs[n].rms_w) for n in PAPER_RANKING}
    text = ", ".join(
        f"{_NAMES[n]} {'unstable' if math.isinf(v) else f'{v:.2g} m'}" for n, v in rms.items()
    )
    return Verdict(rms["pd"] < min(rms["dfs"], rms["lqr-paper"]), f"RMS w(L): {text}")


def _dfs_reduces(r: ReadingResult) -> Verdict:
    run = r.runs["dfs"]
    if run.diverged:
        return Verdict(False, "diverges")
    if len(run.reduction_db) < 2:
        return Verdict(None, f"{len(run.reduction_db)} open-loop modal peak(s) found")
    return Verdict(
        all(v > REDUCTION_DB for v in run.reduction_db),
        ", ".join(f"{v:.1f} dB" for v in run.reduction_db),
        min(run.reduction_db),
    )


_TIP = "the tip deflection w(L, t)"
CLAIMS: tuple[Claim, ...] = (
    Claim("f1", "f1", "natural frequency of mode 1 (Sec. 5, Fig. 5)", "16 Hz",
          "undamped AMM frequency", _frequency(0, 16.0), unit=" Hz"),
    Claim("f2", "f2", "natural frequency of mode 2 (Sec. 5, Fig. 5)", "55 Hz",
          "undamped AMM frequency", _frequency(1, 55.0), unit=" Hz"),
    Claim("ol_ss", "olθss", "open-loop steady-state hub angle (Sec. 5)", "0.014 rad",
          "where the free hub comes to rest, in closed form from x0 and the angular momentum "
          "it carries (docs/modelling-choices.md); none if it drifts", _open_steady,
          unit=" rad (where it comes to rest)"),
    Claim("ol_ts", "olθts", "open-loop settling time of the hub angle (Sec. 5)", "1 s",
          "2 % band around the run's final value; never if the hub drifts", _open_settling,
          unit=" s"),
    Claim("ol_vel", "olθ'", "open-loop hub velocity range (Sec. 5)", "-4 to 6 rad/s",
          "min and max of θ' in the open-loop run, each against the paper's", _open_velocity,
          unit=" rad/s (the range max - min)"),
    Claim("ol_w", "olw", "open-loop modal displacement range (Sec. 5)", "±0.03 m",
          f"peak |w(L, t)|, {_TIP}", _open_deflection, unit=" m (peak |w(L)|)"),
    Claim("dfs_ok", "dfs", "DFS with k = 55, τ = 5 ms gives a stable loop (Sec. 4.1)", "yes",
          "the continuous delay loop stable, the loop sampled at the rate stable and the run's "
          "tip deflection settled", _dfs_stable, unit=" (sampled spectral radius)"),
    Claim("lqrp_ok", "lqrK", "the printed LQR gain gives a stable loop (Sec. 4.2, Fig. 7)",
          "yes", "eig(A - B K) in the left half plane and the sampled loop's spectral radius "
          "< 1", _paper_gain_stable, unit=" (sampled spectral radius)"),
    Claim("K", "K", "the printed K is the LQR gain of the model for Q = 10 blkdiag(I, 0), "
          "R = 1 (Sec. 4.2)", "3.1623 ... 5.1509",
          "each entry of the gain designed on the model within 10 % of the printed one (read "
          "in this reading's order and signs)", _gain_entries, unit=" entries within 10 %"),
    Claim("dfs_0", "dfs0", "DFS: steady state at zero hub angle (Sec. 5)", "0 rad",
          "|θ_inf| within 2 % of the open-loop peak |θ| and θ settled", _at_zero("dfs"),
          unit=" rad"),
    Claim("lqr_0", "lqr0", "LQR: steady state at zero hub angle (Sec. 5)", "0 rad",
          "as for DFS, with the printed gain", _at_zero("lqr-paper"), unit=" rad"),
    Claim("pd_0", "pd0", "PD: steady state at zero hub angle (Sec. 5)", "0 rad",
          "as for DFS", _at_zero("pd"), unit=" rad"),
    Claim("dfs_ts", "dfsts", "DFS: θ, θ' and the vibration settle within 0.25 s (Sec. 5)",
          "≤ 0.25 s", "the largest of the three settling times", _settles_fast("dfs"), unit=" s"),
    Claim("lqr_ts", "lqrts", "LQR: θ, θ' and the vibration settle within 0.25 s (Sec. 5)",
          "≤ 0.25 s", "as for DFS, with the printed gain", _settles_fast("lqr-paper"), unit=" s"),
    Claim("pd_ts", "pdts", "PD: θ, θ' and the vibration settle within 0.25 s (Sec. 5)",
          "≤ 0.25 s", "as for DFS", _settles_fast("pd"), unit=" s"),
    Claim("dfs_4x", "dfs4x", "DFS: fourfold faster settling than open loop (Sec. 5)", "4x",
          f"ratio of the settling times of {_TIP}", _fourfold("dfs"), unit="x"),
    Claim("lqr_4x", "lqr4x", "LQR: fourfold faster settling than open loop (Sec. 5)", "4x",
          "as for DFS, with the printed gain", _fourfold("lqr-paper"), unit="x"),
    Claim("pd_4x", "pd4x", "PD: fourfold faster settling than open loop (Sec. 5)", "4x",
          "as for DFS", _fourfold("pd"), unit="x"),
    Claim("rank", "rank", "ranking by vibration reduction (Fig. 9)", "DFS > PD > LQR",
          "mean over the open-loop modal peaks of the tip-deflection PSD reduction, printed "
          "gain; an unstable loop ranks last and the ranking is then not reproduced",
          _ranking("lqr-paper")),
    Claim("rank_d", "rank*", "ranking by vibration reduction, LQR designed on this model",
          "DFS > PD > LQR", "as the ranking, with the gain designed on the model",
          _ranking("lqr"), counted=False),
    Claim("mode1", "mode1", "LQR reduces the PSD at the first mode only (Sec. 5, Fig. 7)",
          "mode 1 only", f"more than {REDUCTION_DB:g} dB counts as a reduction; printed gain",
          _mode_one_only("lqr-paper")),
    Claim("mode1_d", "mode1*", "LQR designed on this model reduces the first mode only",
          "mode 1 only", "as above, with the gain designed on the model",
          _mode_one_only("lqr"), counted=False),
    Claim("pd_min", "pdmin", "PD gives the smallest oscillations (Sec. 5)", "PD smallest",
          "RMS of w(L, t) over the run: PD's below DFS's and the printed LQR's", _pd_smallest),
    Claim("dfs_psd", "dfsPSD", "DFS reduces the PSD at both natural frequencies (Sec. 5)",
          "both reduced", f"more than {REDUCTION_DB:g} dB at each open-loop peak",
          _dfs_reduces, unit=" dB (the smaller)"),
)  # fmt: skip


def judge(result: ReadingResult) -> dict[str, Verdict]:
    """Every claim's verdict on one reading's results."""
    return {c.key: c.judge(result) for c in CLAIMS}
