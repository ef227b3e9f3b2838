"""The built-in claims of the paper, registered in report order.

Each is one :class:`~verify.claims.registry.Claim`: its statement, the statistic its check
reports, the check (in :mod:`verify.claims.lemmas` or :mod:`verify.claims.lemma4`), its figures
(:mod:`verify.figures`) and its note in report.md (below).
"""

from __future__ import annotations

from collections.abc import Mapping

from verify.claims import lemma4, lemmas
from verify.claims.experiments import EXPERIMENT_CLAIMS
from verify.claims.registry import Claim, add_claim
from verify.figures import lemmas as plots
from verify.reporting.numbers import format_number as _fmt

__all__ = ["BUILTIN_CLAIMS"]


def _lemma1_note(c: dict) -> str:
    d = c["details"]
    const = d.get("constant", {})
    if const.get("status") == "applicable":
        note = (
            f" n^2<zeta_hat> at largest n = {_fmt(const.get('n2_mean_at_largest_n'))} vs kC1 = "
            f"{_fmt(const.get('kC1'))}; limit {_fmt(const.get('limit_estimate'))}; "
            f"pre-asymptotic ends at n = {const.get('pre_asymptotic_ends_at_n')}"
        )
    else:
        note = " k*C1: not applicable (non-Dirichlet learner)"
    if d.get("sign_changes"):
        note += f"; sign changes {d['sign_changes']}"
    return note


def _eq12_note(c: dict) -> str:
    rows = c["details"]["curves"]["eq12"]
    shares = [r["share_var_above_bound"] for r in rows if isinstance(r.get("share_var_above_bound"), int | float)]
    return " max share Var>2nu(D): " + _fmt(max(shares, default=float("nan")), 3)


def _lemma3_note(c: dict) -> str:
    e12 = c["details"].get("eq12_margin", {})
    return f" eq12 margin: {e12.get('verdict')} ({_fmt(e12.get('statistic'), 3)})"


def _lemma4_sub_verdicts(c: dict) -> dict[str, str]:
    d = c["details"]
    return {
        "inherits R-MAX's growth": d["relative_to_R-MAX"]["verdict"],
        "premise known-implies-accurate": d["premise"]["verdict"],
    }


def _lemma4_figures(by_claim: Mapping[str, dict]) -> dict[str, bytes]:
    return lemma4.render_lemma4(by_claim["lemma4"])


BUILTIN_CLAIMS = (
    Claim(
        name="lemma1",
        statement="Lemma 1: the expected learning progress <zeta_hat> of the Dirichlet learner decays as O(1/n^2)",
        statistic="fitted exponent of |<zeta_hat>| in n",
        check=lemmas.check_lemma1,
        kind="rate",
        searchable=True,
        figures=plots.lemma1_figures,
        report_note=_lemma1_note,
        learner_parts=("rate", "constant"),
    ),
    Claim(
        name="eq11",
        statement="eq. 11: the variance of the cross-validation loss is at most <nu>",
        statistic="max over n of Var CV / <nu>",
        check=lemmas.check_eq11,
        kind="bound",
        searchable=True,
        figures=plots.eq11_figures,
    ),
    Claim(
        name="eq12",
        statement="eq. 12: the variance of zeta_hat is at most 2 <nu>",
        statistic="max over n of Var zeta_hat / (2 <nu>)",
        check=lemmas.check_eq12,
        kind="bound",
        searchable=True,
        figures=plots.variance_figures,
        report_note=_eq12_note,
    ),
    Claim(
        name="lemma2",
        statement="Lemma 2: a small |<zeta_hat>| certifies a small model error E||T_hat - T||_1",
        statistic="exponent of E||T_hat - T||_1 in n (upper grid)",
        check=lemmas.check_lemma2,
        kind="rate",
        searchable=True,
        figures=plots.certificate_figures,
    ),
    Claim(
        name="lemma3",
        statement="Lemma 3: with alpha = Phi^-1(1 - delta), zeta_hat + alpha sqrt(nu) < 0 (known) wrongly with probability at most delta",
        statistic="max over (n, delta) of false-known rate - delta (paper margin)",
        check=lemmas.check_lemma3,
        kind="bound",
        searchable=True,
        figures=plots.calibration_figures,
        report_note=_lemma3_note,
    ),
    Claim(
        name="lemma4",
        statement="Lemma 4: zeta-R-MAX is PAC-MDP: its sample complexity grows polynomially in |S| and |A|",
        statistic="AIC(exponential) - AIC(power law) of zeta-R-MAX's sample complexity against |S| on random MDPs (WLS; positive: polynomial)",
        check=lemma4.check_lemma4,
        level="run",
        default=False,
        figures=_lemma4_figures,
        report_note=lemma4.report_note,
        sub_verdicts=_lemma4_sub_verdicts,
        run_in_runner=lemma4.run_in_runner,
    ),
)

for _claim in BUILTIN_CLAIMS + EXPERIMENT_CLAIMS:
    add_claim(_claim)
