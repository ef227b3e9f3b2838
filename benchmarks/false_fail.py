"""False-fail rate of every check on the correct Dirichlet learner, Monte-Carlo path forced.

For each case the exact verdict is computed first; only claims whose exact verdict is "holds"
count. Each (case, seed) then reruns the checks with enumeration disabled (``max_enumeration=0``)
so that every number is Monte-Carlo. Lemma 1 and Lemma 2 use the Dirichlet learner seen only
through ``predict`` (``PlainDirichlet``), otherwise they would use the exact binomial marginals;
in both rate cases the Monte-Carlo control variate (Dirichlet with the case's prior: 0.5 and 1.0)
differs from the learner (prior 1.0 and 0.4), so it reduces the variance without removing it.

Run: ``PYTHONPATH=. python benchmarks/false_fail.py [--seeds 100] [--replicates 20000]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from verify.cases import Budget, Case
from verify.claims.lemmas import run_checks
from verify.stats import clopper_pearson
from zeta_theory.reference import PredictOnlyDirichlet as PlainDirichlet


def cases():
    return [
        Case("near-eq11", p=(0.8, 0.2), prior=0.5, k=1, n=(4, 5, 6), claims=("eq11", "eq12", "lemma3")),
        # at the boundary: exact Var CV / <nu> = 0.9974 at n = 4 (the bound holds by 0.3%)
        Case("boundary-eq11", p=(0.95, 0.05), prior=0.48, k=1, n=(4,), claims=("eq11",)),
        Case("three", p=(0.5, 0.3, 0.2), prior=1.0, k=2, n=(6, 10, 20), claims=("eq11", "eq12", "lemma3")),
        # the case prior (0.5) is the control variate's; the learner has a = 1: with equal priors the
        # control variate would be the learner itself and every "Monte-Carlo" mean exact
        Case(
            "rates",
            p=(0.5, 0.5),
            prior=0.5,
            k=1,
            n=(10, 20, 40, 80, 160),
            learner=PlainDirichlet(1.0),
            claims=("lemma1", "lemma2", "eq11", "eq12", "lemma3"),
        ),
        # the control variate (Dirichlet, a = 1) differs from the learner (a = 0.4): imperfect
        Case(
            "rates-cv",
            p=(0.6, 0.4),
            prior=1.0,
            k=2,
            n=(15, 30, 60, 120, 240),
            learner=PlainDirichlet(0.4),
            claims=("lemma1", "lemma2", "lemma3"),
        ),
    ]


def measure(seeds: int, replicates: int, alpha: float = 0.01):
    exact_b = Budget("exact", mc_replicates=1, max_enumeration=10**9, search_examples=0, alpha=alpha)
    mc_b = Budget("mc", mc_replicates=replicates, max_enumeration=0, search_examples=0, alpha=alpha)
    tally: dict[str, list[int]] = {}
    for case in cases():
        truth = {r.claim: r.verdict for r in run_checks(case, budget=exact_b, rng=0)}
        for seed in range(seeds):
            for r in run_checks(case, budget=mc_b, rng=np.random.SeedSequence([seed, 12345])):
                if truth[r.claim] != "holds":
                    continue
                t = tally.setdefault(r.claim, [0, 0, 0, 0])  # fails, holds, inconclusive, runs
                t[("fails", "holds", "inconclusive").index(r.verdict)] += 1
                t[3] += 1
    return tally


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--replicates", type=int, default=20_000)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    tally = measure(args.seeds, args.replicates)
    print(f"{'claim':8s} {'runs':>5s} {'fails':>6s} {'holds':>6s} {'inconcl':>8s} {'false-fail rate (95% CP)':>28s}")
    for claim, (f, h, i, n) in sorted(tally.items()):
        lo, hi = clopper_pearson(f, n, 0.05)
        print(f"{claim:8s} {n:5d} {f:6d} {h:6d} {i:8d} {f / n:10.4f} [{lo:.4f}, {hi:.4f}]")
    print(f"({args.replicates} replicates per n, alpha=0.01, {time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
