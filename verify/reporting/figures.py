"""Tables and figures for the notebooks (``notebooks/0*.ipynb``): every number a notebook shows comes
from a function here, which calls the checks of :mod:`verify.claims.lemmas` and
:func:`verify.check_learner` or :func:`verify.check_estimator`; the notebooks only choose parameters and display.

The figures are drawn in :mod:`verify.figures.notebooks` (``plot_*``, :func:`to_png`; re-exported
here, the notebooks' import path). The notebooks also show the toolkit's own report figures
(:func:`case_pngs`, :func:`lemma1_overlays`), the same as ``zeta-verify`` writes.
"""

from __future__ import annotations

import math
import os
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from verify.cases import BUDGETS, Budget, Case
from verify.claims.builtin import EQ11, EQ12, LEMMA1, LEMMA2, LEMMA3
from verify.claims.lemmas import check_lemma1, run_checks
from verify.figures import notebooks as _drawn

# The notebooks' figures, drawn in verify.figures; re-exported: this module is the notebooks' import path.
from verify.figures.notebooks import NOTEBOOK_DPI, plot_final_errors, plot_lemma1_constant, to_png
from verify.reporting.numbers import format_number
from verify.reporting.plots import overlay_figures, render_case
from verify.running.store import to_jsonable

__all__ = [
    "NOTEBOOK_BUDGET_ENV",
    "NOTEBOOK_DPI",
    "case_pngs",
    "check_budget",
    "format_table",
    "learner_rate_summary",
    "lemma1_constant_table",
    "lemma1_overlays",
    "lemma1_summary",
    "notebook_budget",
    "plot_estimator_convergence",
    "plot_final_errors",
    "plot_learner_rates",
    "plot_lemma1_constant",
    "plot_variance_calibration",
    "status_counts",
    "status_table",
    "to_png",
    "variance_calibration",
    "variance_summary",
]

NOTEBOOK_BUDGET_ENV = "ZETA_NOTEBOOK_BUDGET"
_NB_BUDGETS = ("smoke",) + tuple(BUDGETS)


def notebook_budget(default: str = "quick") -> str:
    """The notebooks' effort: ``ZETA_NOTEBOOK_BUDGET`` (``smoke`` for the test suite, or a budget)."""
    b = os.environ.get(NOTEBOOK_BUDGET_ENV) or default
    if b not in _NB_BUDGETS:
        raise ValueError(f"{NOTEBOOK_BUDGET_ENV}={b!r} must be one of {', '.join(_NB_BUDGETS)}")
    return b


def check_budget(nb_budget: str) -> Budget:
    """The check budget behind a notebook budget (``smoke`` is ``quick`` with no search)."""

    if nb_budget == "smoke":
        return replace(BUDGETS["quick"], name="smoke", search_examples=10)
    return BUDGETS[nb_budget]


def format_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str] | None = None) -> str:
    """A fixed-width text table (reads well in a notebook's committed output)."""
    rows = list(rows)
    if not rows:
        return "(no rows)"
    columns = list(columns or rows[0].keys())
    cells = [[format_number(r.get(c)) for c in columns] for r in rows]
    w = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(columns)]
    lines = ["  ".join(c.ljust(w[i]) for i, c in enumerate(columns)), "  ".join("-" * x for x in w)]
    lines += ["  ".join(v.ljust(w[i]) for i, v in enumerate(row)) for row in cells]
    return "\n".join(lines)


#: the record name of Lemma 1's rate in check_learner's and check_estimator's records
_RATE_CHECK = f"{LEMMA1}_rate"


def plot_variance_calibration(rows: Sequence[Mapping[str, Any]]):
    """:func:`verify.figures.notebooks.plot_variance_calibration` on the rows of
    :func:`variance_calibration` (eq. 11, eq. 12 and Lemma 3)."""
    return _drawn.plot_variance_calibration(rows, claims=(EQ11, EQ12, LEMMA3))


def plot_learner_rates(statuses_by_learner: Mapping[str, Sequence[Any]], case: str = "rate-binary"):
    """:func:`verify.figures.notebooks.plot_learner_rates` on ``check_learner``'s records of
    Lemma 1's rate and Lemma 2 on ``case``."""
    return _drawn.plot_learner_rates(statuses_by_learner, case, checks=(_RATE_CHECK, LEMMA2))


def plot_estimator_convergence(
    statuses_by_estimator: Mapping[str, Sequence[Any]],
    rate_case: str = "rate-binary",
    calib_case: str = "calib-three",
    delta: float = 0.05,
):
    """:func:`verify.figures.notebooks.plot_estimator_convergence` on ``check_estimator``'s records
    of Lemma 1's rate and eq. 12 on ``rate_case`` and of Lemma 3 on ``calib_case``."""
    return _drawn.plot_estimator_convergence(
        statuses_by_estimator, rate_case, calib_case, delta, checks=(_RATE_CHECK, EQ12, LEMMA3)
    )


def _check_dicts(results) -> list[dict]:

    return [to_jsonable(r.to_dict()) for r in results]


def case_pngs(results, *, dpi: int = NOTEBOOK_DPI) -> dict[str, bytes]:
    """The report figures of one case (``zeta-verify lemmas``'s ``plots/<case>-<kind>.png``) from its
    CheckResults, as PNG bytes by kind (``lemma1``, ``variance``, ``calibration``, ``certificate``)."""

    drawn = render_case(_check_dicts(results), "png", dpi)
    return {k: v for k, v in drawn.items() if isinstance(v, bytes)}


def lemma1_overlays(rows: Sequence[Mapping[str, Any]], field: str = "prior", *, dpi: int = NOTEBOOK_DPI) -> list[bytes]:
    """``zeta-verify plot --overlay field`` on the rows of :func:`lemma1_constant_table`: one PNG per
    group of cases that differ only in ``field``, each case with its predicted ``k C1 / n^2``."""

    return [png for _, png in overlay_figures(_check_dicts(r["result"] for r in rows), field, "png", dpi).values()]


# ----------------------------------------------------------------------- notebook 01: Lemma 1
def lemma1_constant_table(
    distributions: Mapping[str, Sequence[float]],
    priors: Iterable[float],
    *,
    k: int,
    n: Sequence[int],
    budget: str | Budget = "quick",
) -> list[dict[str, Any]]:
    """Lemma 1 for the Dirichlet learner over distributions x priors (exact binomial marginals).

    One row per (distribution, prior): the fitted exponent and verdict of
    :func:`~verify.claims.lemmas.check_lemma1`, ``n^2 <zeta_hat>`` at the largest n, its extrapolated limit,
    the predicted ``k*C1`` and where the pre-asymptotic regime ends; ``row["result"]`` is the
    CheckResult (its curve has ``n^2 <zeta_hat>`` per n).
    """

    rows = []
    for name, p in distributions.items():
        for a in priors:
            case = Case(f"{name}-a{a:g}", p=tuple(p), prior=float(a), k=k, n=tuple(n), claims=(LEMMA1,))
            r = check_lemma1(case, budget=budget, rng=0)
            const = r.details["constant"]
            rows.append(
                {
                    "p": name,
                    "prior": a,
                    "verdict": r.verdict,
                    "exponent": r.statistic,
                    "n2_mean_at_max_n": const.get("n2_mean_at_largest_n"),
                    "limit": const.get("limit_estimate"),
                    "kC1": const.get("kC1"),
                    "limit_matches_kC1": const.get("consistent_with_kC1"),
                    "pre_asymptotic_ends_at_n": const.get("pre_asymptotic_ends_at_n"),
                    "result": r,
                }
            )
    return rows


def lemma1_summary(rows: Sequence[Mapping[str, Any]]) -> str:
    """What :func:`lemma1_constant_table` found, in a few printed lines: the verdicts, the range of
    the fitted exponents, ``n^2 <zeta_hat> / (k C1)`` at the largest n, and where the
    pre-asymptotic regime ends per prior."""

    verdicts = Counter(r["verdict"] for r in rows)
    ex = np.array([float(r["exponent"]) for r in rows])
    ratio = np.array([float(r["n2_mean_at_max_n"]) / float(r["kC1"]) for r in rows])
    lines = [
        f"{len(rows)} cases: " + ", ".join(f"{v} {k}" for k, v in verdicts.items()),
        f"fitted exponents from {format_number(ex.min(), 3)} to {format_number(ex.max(), 3)} (Lemma 1: -2)",
        f"n^2 <zeta_hat> / kC1 at the largest n: {format_number(ratio.min(), 3)} to {format_number(ratio.max(), 3)}",
        f"limit consistent with kC1: {sum(bool(r['limit_matches_kC1']) for r in rows)} of {len(rows)}",
    ]
    for a in dict.fromkeys(r["prior"] for r in rows):
        ends = [f"{r['p']} {r['pre_asymptotic_ends_at_n']}" for r in rows if r["prior"] == a]
        lines.append(f"prior {a:g}: within 10% of the first-order prediction from n = {', '.join(ends)}")
    return "\n".join(lines)


# ----------------------------------------------------------- notebook 02: eqs. 11-12, Lemma 3
def variance_calibration(
    cases: Sequence[Case], *, budget: str | Budget = "quick", rng: Any = 0
) -> list[dict[str, Any]]:
    """eq. 11, eq. 12 and Lemma 3 per case (one shared sample per case): a row per case with the
    three verdicts and statistics, the share of datasets with ``Var zeta_hat > 2 nu(D)``, and the
    CheckResults (``row["results"]``)."""

    rows = []
    for case in cases:
        res = {r.claim: r for r in run_checks(case, claims=(EQ11, EQ12, LEMMA3), budget=budget, rng=rng)}
        row: dict[str, Any] = {"case": case.name, "prior": case.prior, "n": f"{case.n[0]}..{case.n[-1]}"}
        for cl in (EQ11, EQ12, LEMMA3):
            if cl in res:
                row[cl] = f"{res[cl].verdict} ({format_number(res[cl].statistic, 3)})"
        if EQ12 in res:
            shares = [r.get("share_var_above_bound", math.nan) for r in res[EQ12].details["curves"][EQ12]]
            row["max_share_var_gt_2nu"] = float(np.nanmax(shares)) if shares else math.nan
        row["results"] = res
        rows.append(row)
    return rows


def variance_summary(rows: Sequence[Mapping[str, Any]]) -> str:
    """Per case of :func:`variance_calibration`: the largest ratios of eqs. 11 and 12 (bound 1), the
    largest share of datasets with ``Var zeta_hat > 2 nu(D)``, and Lemma 3's largest excess of
    the false-known rate over delta with the smallest n from which no delta is exceeded."""
    lines = []
    for row in rows:
        res = row["results"]
        parts = []
        for cl in (EQ11, EQ12):
            if cl in res:
                ratios = [float(r["ratio"]) for r in res[cl].details["curves"][cl]]
                parts.append(f"max {cl} ratio {format_number(max(ratios), 3)}")
        if "max_share_var_gt_2nu" in row:
            parts.append(f"datasets with Var > 2 nu(D): up to {format_number(row['max_share_var_gt_2nu'], 2)}")
        if LEMMA3 in res:
            c = [r for r in res[LEMMA3].details["curves"][LEMMA3] if r["margin"] == "paper"]
            worst: dict[int, float] = {}  # per n, the largest excess of the rate over its delta
            for r in c:
                worst[r["n"]] = max(worst.get(r["n"], -1.0), float(r["false_known_rate"]) - float(r["delta"]))
            ns = sorted(worst)
            ok_from = next((n for i, n in enumerate(ns) if all(worst[m] <= 0 for m in ns[i:])), None)
            parts.append(
                f"Lemma 3 {res[LEMMA3].verdict}: rate - delta up to {format_number(max(worst.values()), 3)}, "
                + (f"within delta from n = {ok_from}" if ok_from is not None else "above delta at the largest n")
            )
        lines.append(f"{row['case']}: " + "; ".join(parts))
    return "\n".join(lines)


# -------------------------------------------------------------- notebook 04: your own learner
def status_counts(statuses) -> dict[str, int]:
    return {k: sum(s.status == k for s in statuses) for k in ("passed", "failed", "xfail", "skipped")}


def status_table(statuses_by_learner: Mapping[str, Sequence[Any]], *, only_problems: bool = True) -> str:
    """One line per learner with its status counts, then the failed checks with their messages."""
    lines = []
    for label, sts in statuses_by_learner.items():
        c = status_counts(sts)
        lines.append(f"{label}: {c['passed']} passed, {c['failed']} failed, {c['xfail']} xfail, {c['skipped']} skipped")
        for s in sts:
            if s.status == "failed" or (not only_problems and s.status != "passed"):
                lines.append(f"    {s.message[:220]}{'...' if len(s.message) > 220 else ''}")
    return "\n".join(lines)


def learner_rate_summary(statuses_by_learner: Mapping[str, Sequence[Any]]) -> str:
    """One line per learner: the fitted Lemma 1 exponent on each rate case (with its verdict)."""
    lines = []
    for label, sts in statuses_by_learner.items():
        parts = [
            f"{s.check.split('[', 1)[1].rstrip(']')} {format_number(float(s.result.statistic), 3)} ({s.status})"
            for s in sts
            if s.check.startswith(f"{_RATE_CHECK}[") and s.result is not None
        ]
        lines.append(f"{label}: Lemma 1 exponents " + ("; ".join(parts) if parts else "none computed"))
    return "\n".join(lines)
