"""The estimator kernel against one np.log pass, measured in the same run.

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_estimator.py [--quick] [--repeats R] [--json FILE]

zeta_hat + nu (``PaperEstimator(learner).estimate(head, tail)``, eqs. 7 and 9) and zeta (eq. 8)
over N = 10^6 datasets (S = 5, n = 50, k = 10, integer counts), for a scalar and a per-successor
prior, against the baseline: one ``np.log`` pass over an (N, S) float64 array of the same counts.
The reference is the direct evaluation the tabulated kernel replaced (a masked log per call; a
copy of it below), timed on the same data. Target: the kernel within 3x of the log pass.

Each ratio is the median of ``--repeats`` timings (CPU time of this process); also printed: the
largest difference from the reference, relative to ``|CV(D^{-k})| + |CV(D)|`` for zeta_hat and to
nu for nu.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import zeta_theory as zt


def reference_cv_nu(counts, prior):
    """CV and nu of the Dirichlet learner, evaluated directly (the kernel before tabulation)."""
    counts = np.asarray(counts, dtype=np.float64)
    S = counts.shape[-1]
    p = np.asarray(prior, dtype=np.float64)
    a = np.full(S, float(p)) if p.ndim == 0 else p
    n = counts @ np.ones(S)
    shift = (p - 1.0) if p.ndim == 0 else (a - 1.0)
    log_num = np.zeros(counts.shape)
    with np.errstate(invalid="ignore", divide="ignore"):
        np.log(counts + shift, out=log_num, where=counts > 0)
        log_den = np.log(n - 1.0 + a.sum())
        mean_log = np.einsum("...j,...j->...", counts, log_num) / n
        infinite = np.isneginf(mean_log)
        cv = log_den - mean_log
        dev = log_num - mean_log[..., None]
        dev *= dev
        nu = np.einsum("...j,...j->...", counts, dev) / n
    return np.where(infinite, np.inf, cv), np.where(infinite, np.inf, nu)


def reference_estimate(head, tail, prior):
    """``(zeta_hat, nu, |CV(D^{-k})| + |CV(D)|)``: the reference's three masked logs."""
    h = head.astype(np.float64)
    c = h + tail
    cv_h = reference_cv_nu(h, prior)[0]
    cv, nu = reference_cv_nu(c, prior)
    return cv_h - cv, nu, np.abs(cv_h) + np.abs(cv)


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return float(np.median(times))


def bench(N, repeats, seed=0):
    rng = np.random.default_rng(seed)
    S, n, k = 5, 50, 10
    p = rng.dirichlet(np.ones(S))
    head = rng.multinomial(n - k, p, size=N)
    tail = rng.multinomial(k, p, size=N)
    counts = (head + tail).astype(np.float64)
    rows = []
    for label, prior in (("prior 1", 1.0), ("prior (0.1, 1, 2, 3, 4.5)", np.array([0.1, 1.0, 2.0, 3.0, 4.5]))):
        learner = zt.DirichletLearner(prior)
        est = zt.PaperEstimator(learner)
        with np.errstate(divide="ignore"):
            t_log = median_time(lambda: np.log(counts), repeats)
        t_new = median_time(lambda: est.estimate(head, tail), repeats)
        t_zeta = median_time(lambda: zt.zeta(head, tail, learner, 1.0), repeats)
        t_ref = median_time(lambda: reference_estimate(head, tail, prior), repeats)
        zh, nu = est.estimate(head, tail)
        zr, nr, scale = reference_estimate(head, tail, prior)
        fin = np.isfinite(zr) & np.isfinite(nr)
        rows.append(
            {
                "prior": label,
                "N": N,
                "log_pass_s": t_log,
                "kernel_s": t_new,
                "zeta_s": t_zeta,
                "reference_s": t_ref,
                "kernel_ratio": t_new / t_log,
                "zeta_ratio": t_zeta / t_log,
                "reference_ratio": t_ref / t_log,
                "max_rel_diff_zeta_hat": float(np.max(np.abs(zh[fin] - zr[fin]) / scale[fin])),
                "max_rel_diff_nu": float(np.max(np.abs(nu[fin] - nr[fin]) / np.maximum(nr[fin], 1e-300))),
            }
        )
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="10^5 datasets instead of 10^6 (a smoke run)")
    ap.add_argument("--repeats", type=int, default=7, help="timings per quantity (median reported)")
    ap.add_argument("--json", help="also write the numbers to this file")
    args = ap.parse_args(argv)
    rows = bench(100_000 if args.quick else 1_000_000, args.repeats)
    print("zeta_hat + nu (PaperEstimator.estimate) and zeta, S = 5, n = 50, k = 10, against one np.log pass")
    for r in rows:
        print(
            f"  {r['prior']:26s} N={r['N']:8d}  log pass {r['log_pass_s'] * 1e3:7.1f} ms  "
            f"kernel {r['kernel_ratio']:5.2f}x  zeta {r['zeta_ratio']:5.2f}x  reference {r['reference_ratio']:5.2f}x  "
            f"max rel diff zeta_hat {r['max_rel_diff_zeta_hat']:.1e}, nu {r['max_rel_diff_nu']:.1e}"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
