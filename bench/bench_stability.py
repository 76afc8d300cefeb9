"""Delay-stability speed: flexarm's C++ analysis against the same method in plain numpy/scipy.

The same spectral method on both sides, in the same process: crossing frequencies from the
eigenvalues of the Hamiltonian [A_P, b b^T; -h h^T, -A_P^T] polished by Newton on log|G(jw)|,
and the rightmost roots from the rank-one reduced Chebyshev collocation of the infinitesimal
generator (n + M unknowns, M = ceil(1.5 w tau) + 20), the persistent s = 0 removed, the
rightmost eigenvalues refined by Newton on det(sI - A_P + b h^T e^{-s tau}). The numpy side
uses LAPACK (numpy.linalg.eigvals, which balances) and numpy's complex solves. Each result is
checked against flexarm's before it is timed; the median times and their ratios are printed.

  (1) one analysis: the paper's DFS loop, k = 55, tau = 5 ms, crossings + 6 rightmost roots;
  (2) a 100 x 100 chart of the continuous spectral abscissa over k in [5, 150] N m/rad and
      tau in [0.5, 30] ms (with --sampled also the sampled loop's spectral radius at 1 kHz);
  (3) the sampled-only chart on the same grid at 1 kHz: flexarm's exact gain boundary per delay
      (stability_chart(..., continuous=False)) against numpy.linalg.eigvals of the lifted
      matrix at every point, and the points where their verdicts differ.

Run: python bench/bench_stability.py [--modes 2] [--grid 100] [--sampled]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy import linalg
from timing import median_time

import flexarm

# ---- the same method in numpy --------------------------------------------------------------


def cheb(M: int) -> np.ndarray:
    j = np.arange(M + 1)
    x = np.sin(np.pi * (M - 2.0 * j) / (2.0 * M))
    c = np.hstack([2.0, np.ones(M - 1), 2.0]) * (-1.0) ** j
    D = np.outer(c, 1.0 / c) / (x[:, None] - x[None, :] + np.eye(M + 1))
    np.fill_diagonal(D, 0.0)
    np.fill_diagonal(D, -D.sum(axis=1))
    return D


def transfer(Ap: np.ndarray, b: np.ndarray, h: np.ndarray, s: complex) -> tuple[complex, complex]:
    lu = linalg.lu_factor(s * np.eye(Ap.shape[0]) - Ap)
    x = linalg.lu_solve(lu, b.astype(complex))
    y = linalg.lu_solve(lu, x)
    return complex(h @ x), complex(-(h @ y))


def crossings(Ap: np.ndarray, b: np.ndarray, h: np.ndarray, persistent: bool) -> list[float]:
    n = Ap.shape[0]
    H = np.block([[Ap, np.outer(b, b)], [-np.outer(h, h), -Ap.T]])
    ev = np.linalg.eigvals(H)
    if persistent:
        ev = ev[np.argsort(np.abs(ev))][2:]
    scale = float(np.exp(np.mean(np.log(np.abs(np.linalg.eigvals(Ap))))))
    found: list[float] = []
    for lam in ev:
        if lam.imag <= 1e-9 * scale or abs(lam.real) > 1e-6 * abs(lam):
            continue
        w = lam.imag
        for _ in range(60):
            g, dg = transfer(Ap, b, h, 1j * w)
            step = math.log(abs(g)) / -(dg / g).imag
            step = math.copysign(min(abs(step), 0.5 * w), step)
            w -= step
            if abs(step) <= 1e-15 * w:
                break
        if all(abs(w - f) > 1e-9 * w for f in found):
            found.append(w)
    del n
    return sorted(found, reverse=True)


def newton(
    Ap: np.ndarray, b: np.ndarray, h: np.ndarray, s: complex, tau: float
) -> tuple[complex, float]:
    n = Ap.shape[0]
    eye = np.eye(n)
    bh = np.outer(b, h)
    prev = math.inf
    for _ in range(40):
        e = np.exp(-s * tau)
        try:
            inv = np.linalg.inv(s * eye - Ap + e * bh)
        except np.linalg.LinAlgError:  # s is a root to rounding
            break
        trace = np.trace(inv) - tau * e * (h @ inv @ b)
        step = 1.0 / trace
        s = s - step
        if abs(step) <= 1e-15 * abs(s) or abs(step) >= 0.5 * prev:
            break
        prev = abs(step)
    try:
        g, _ = transfer(Ap, b, h, s)
    except (np.linalg.LinAlgError, ValueError):
        return s, 1.0
    ge = g * np.exp(-s * tau)
    return s, abs(1.0 + ge) / (1.0 + abs(ge))


def nodes(w: float, tau: float) -> int:
    return int(min(400, max(20, math.ceil(1.5 * w * tau) + 20)))


def rightmost(Ap, b, h, v0, tau, M, count):
    n = Ap.shape[0]
    D = cheb(M) * (2.0 / tau)
    L = np.zeros((n + M, n + M))
    L[:n, :n] = Ap
    L[:n, n + M - 1] = -b
    L[n:, :n] = np.outer(D[1:, 0], h)
    L[n:, n:] = D[1:, 1:]
    # deflate the persistent s = 0: eigenvector [v0; (h^T v0) 1]
    v = np.concatenate([v0, np.full(M, h @ v0)])
    Q, _ = np.linalg.qr(v[:, None], mode="complete")
    Ld = (Q.T @ L @ Q)[1:, 1:]
    ev = np.linalg.eigvals(Ld)
    ev = ev[ev.imag >= -1e-8 * np.abs(ev)]
    ev = ev[np.argsort(-ev.real)][: 2 * count + 2]
    roots: list[complex] = []
    for lam in ev:
        s, res = newton(Ap, b, h, complex(lam), tau)
        if res > 1e-10:
            continue
        s = complex(s.real, abs(s.imag))
        if all(abs(s - r) > 1e-8 * abs(s) for r in roots):
            roots.append(s)
    roots.sort(key=lambda z: -z.real)
    return roots[:count]


def numpy_analysis(A, b, c, k, tau, count=6):
    Ap, h = A - k * np.outer(b, c), -k * c
    _, _, vt = np.linalg.svd(Ap - np.outer(b, h))
    v0 = vt[-1]
    ws = crossings(Ap, b, h, True)
    roots = rightmost(Ap, b, h, v0, tau, nodes(max(ws), tau), count)
    need = nodes(max(abs(r) for r in roots), tau)
    if need > nodes(max(ws), tau):
        roots = rightmost(Ap, b, h, v0, tau, need, count)
    return ws, roots


def numpy_chart(A, b, c, gains, delays, sampled, rate_hz):
    n = A.shape[0]
    out = np.empty((gains.size, delays.size))
    rho = np.empty_like(out) if sampled else None
    if sampled:
        E = linalg.expm(np.block([[A, b[:, None]], [np.zeros((1, n + 1))]]) / rate_hz)
        Phi, Gam = E[:n, :n], E[:n, n]
    for i, k in enumerate(gains):
        Ap, h = A - k * np.outer(b, c), -k * c
        _, _, vt = np.linalg.svd(Ap - np.outer(b, h))
        v0 = vt[-1]
        w = max(crossings(Ap, b, h, True), default=0.0)
        for j, tau in enumerate(delays):
            out[i, j] = rightmost(Ap, b, h, v0, tau, nodes(w, tau), 3)[0].real
            if sampled:
                d = max(1, round(tau * rate_hz))
                L = np.zeros((n + d, n + d))
                L[:n, :n] = Phi - k * np.outer(Gam, c)
                L[:n, n + d - 1] = -Gam
                L[n, :n] = h
                L[n + np.arange(1, d), n + np.arange(d - 1)] = 1.0
                z = np.linalg.eigvals(L)
                rho[i, j] = np.max(np.abs(np.delete(z, np.argmin(np.abs(z - 1.0)))))
    return out, rho


def numpy_sampled_chart(A, b, c, gains, delays, rate_hz):
    """The sampled loop's spectral radius at every grid point, the persistent z = 1 left out:
    numpy.linalg.eigvals of the lifted matrix per point (what a user would write)."""
    n = A.shape[0]
    E = linalg.expm(np.block([[A, b[:, None]], [np.zeros((1, n + 1))]]) / rate_hz)
    Phi, Gam = E[:n, :n], E[:n, n]
    rho = np.empty((gains.size, delays.size))
    for i, k in enumerate(gains):
        for j, tau in enumerate(delays):
            d = max(1, round(tau * rate_hz))
            L = np.zeros((n + d, n + d))
            L[:n, :n] = Phi - k * np.outer(Gam, c)
            L[:n, n + d - 1] = -Gam
            L[n, :n] = -k * c
            L[n + np.arange(1, d), n + np.arange(d - 1)] = 1.0
            z = np.linalg.eigvals(L)
            rho[i, j] = np.max(np.abs(np.delete(z, np.argmin(np.abs(z - 1.0)))))
    return rho


# ---- the benchmark ---------------------------------------------------------------------------


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modes", type=int, default=2, help="assumed modes (default 2)")
    parser.add_argument("--grid", type=int, default=100, help="chart is grid x grid (100)")
    parser.add_argument("--sampled", action="store_true", help="chart the sampled loop too")
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args()

    model = flexarm.AmmModel(flexarm.BeamParameters(), args.modes)
    A, b = model.A, model.B[:, 0]
    c = np.zeros(model.n_states)
    c[0] = 1.0
    k, tau = 55.0, 0.005
    print(
        f"delay stability, {args.modes} modes ({model.n_states} states), "
        "median of repeated runs, same process"
    )

    ours = flexarm.delay_stability(model, k=k, tau=tau, sampled=False)
    ws, roots = numpy_analysis(A, b, c, k, tau)
    w_err = max(abs(a - c.omega_rad_s) / a for a, c in zip(ws, ours.crossings, strict=True))
    r_err = max(abs(a - r.s) / abs(a) for a, r in zip(roots, ours.rightmost_roots, strict=True))
    t_c = median_time(
        lambda: flexarm.delay_stability(model, k=k, tau=tau, sampled=False), args.repeats
    )
    t_n = median_time(lambda: numpy_analysis(A, b, c, k, tau), max(5, args.repeats // 5))
    print(f"\none analysis (k = {k:g}, tau = {tau * 1e3:g} ms: crossings + 6 rightmost roots)")
    print(f"  flexarm (C++, from Python)  {t_c * 1e3:10.3f} ms   x{1.0:8.2f}")
    print(
        f"  numpy/scipy, same method    {t_n * 1e3:10.3f} ms   x{t_n / t_c:8.2f}   "
        f"crossings differ by {w_err:.1e}, roots by {r_err:.1e} (relative)"
    )

    gains = np.linspace(5.0, 150.0, args.grid)
    delays = np.linspace(0.0005, 0.03, args.grid)
    t0 = time.perf_counter()
    chart = flexarm.stability_chart(model, gains, delays, sampled=args.sampled)
    t_cc = time.perf_counter() - t0
    t0 = time.perf_counter()
    a_np, rho_np = numpy_chart(A, b, c, gains, delays, args.sampled, 1000.0)
    t_nc = time.perf_counter() - t0
    diff = np.abs(chart.spectral_abscissa - a_np) / np.maximum(1.0, np.abs(a_np))
    sign = int(np.sum((chart.spectral_abscissa < 0) != (a_np < 0)))
    what = "abscissa + sampled radius" if args.sampled else "continuous spectral abscissa"
    print(f"\n{args.grid} x {args.grid} chart ({what}; one run each)")
    print(f"  flexarm (C++, from Python)  {t_cc:10.3f} s    x{1.0:8.2f}")
    print(
        f"  numpy/scipy, same method    {t_nc:10.3f} s    x{t_nc / t_cc:8.2f}   "
        f"abscissa differs by {diff.max():.1e} (relative), stability verdict at "
        f"{sign} of {diff.size} points"
    )
    if args.sampled and rho_np is not None and chart.spectral_radius is not None:
        print(f"  sampled radius differs by {np.abs(chart.spectral_radius - rho_np).max():.1e}")

    # the sampled-only chart: the exact gain boundary per delay against an eigenvalue problem
    # per point
    t0 = time.perf_counter()
    sampled = flexarm.stability_chart(model, gains, delays, continuous=False)
    t_sc = time.perf_counter() - t0
    t0 = time.perf_counter()
    rho = numpy_sampled_chart(A, b, c, gains, delays, 1000.0)
    t_sn = time.perf_counter() - t0
    away = np.abs(rho - 1.0) > 1e-6
    disagree = int(np.sum(sampled.sampled_stable[away] != (rho < 1.0)[away]))
    print(f"\n{args.grid} x {args.grid} sampled-only chart at 1 kHz (one run each)")
    print(f"  flexarm, exact gain boundary  {t_sc:10.3f} s    x{1.0:8.2f}")
    print(
        f"  numpy eigvals per point       {t_sn:10.3f} s    x{t_sn / t_sc:8.2f}   "
        f"verdict differs at {disagree} of {int(away.sum())} points off |z| = 1 by 1e-6"
    )


if __name__ == "__main__":
    main()
