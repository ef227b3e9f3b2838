"""The reference likelihood learners' zeta_hat and nu against one np.log pass, in the same run.

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_likelihood.py [--datasets N] [--n 50] [--repeats R] [--json FILE]

For each reference learner (Gaussian with unknown variance, Gaussian with known variance, Poisson,
linear-Gaussian regression with two features, the Dirichlet learner on three categories),
``likelihood_zeta_hat_and_nu(data, learner, k=1)`` (eqs. 7 and 9 through the closed-form
leave-one-out and the one code path of :mod:`zeta_theory.likelihood`) over N = 10^6 datasets of
n = 50 observations, against the baseline: one ``np.log`` pass (into a preallocated array) over the
same number N n of float64 observations. Target: every learner within 10x of the log pass.

The call is the public one, validation included. With numba installed (the ``fast`` extra) the
maximum-likelihood normal model and least squares of two coefficients take their fused compiled
kernels (``loo_estimates``; numba's on-disk cache, so the first repeat may include a compilation);
without it they take the numpy kernels of ``loo_logpdf``. The categorical learner works from each
dataset's label counts (numpy).

Each ratio is the median over ``--repeats`` timings of the CPU time of this process.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import zeta_theory as zt


def _cpu(fn) -> float:
    t = time.process_time()
    fn()
    return time.process_time() - t


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--datasets", type=int, default=10**6)
    ap.add_argument("--n", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    N, n = args.datasets, args.n
    rng = np.random.default_rng(0)
    cases = {
        "gaussian (mean, variance)": (zt.GaussianLearner(), zt.GaussianLaw()),
        "gaussian (known variance)": (zt.GaussianLearner(variance=1.0), zt.GaussianLaw()),
        "poisson": (zt.PoissonLearner(), zt.PoissonLaw(3.0)),
        "linear-gaussian (p = 2)": (zt.LinearGaussianLearner(), zt.RegressionLaw()),
        "categorical (Dirichlet, S = 3)": (zt.CategoricalLearner(3, 1.0), zt.CategoricalLaw((0.6, 0.3, 0.1))),
    }
    base_x = rng.uniform(0.5, 2.0, size=(N, n))
    out_buf = np.empty_like(base_x)
    log_t = float(np.median([_cpu(lambda b=out_buf: np.log(base_x, out=b)) for _ in range(args.repeats)]))
    rows = {}
    print(f"{N} datasets of n = {n}; one np.log pass over {N * n} float64: {log_t:.3f} s CPU")
    for name, (learner, law) in cases.items():
        data = law.sample(rng, (N, n))
        t = float(
            np.median(
                [_cpu(lambda d=data, lr=learner: zt.likelihood_zeta_hat_and_nu(d, lr, 1)) for _ in range(args.repeats)]
            )
        )
        rows[name] = {"seconds": t, "ratio_to_log": t / log_t}
        print(f"  {name:32s} {t:7.3f} s CPU  = {t / log_t:5.2f} x the log pass")
    result = {"datasets": N, "n": n, "log_seconds": log_t, "learners": rows}
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2)
    return result


if __name__ == "__main__":
    main()
