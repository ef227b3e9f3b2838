"""Measured error rates of verdict rules: :func:`calibrate` (``zeta-verify calibrate``).

Every registered claim with a ``calibration`` field (:class:`verify.claims.registry.Claim`) gives
*families* (:class:`verify.claims.api.CalibrationFamily`): synthetic data whose truth is known
(``holds`` or ``fails``), each drawn and run through the claim's verdict rule by
``family.simulate(rng)``. For each family, ``sets`` data sets are drawn; set ``i`` of the family
``(claim, name)`` draws from ``SeedSequence(seed, spawn_key=(crc32(claim), crc32(name), i))``
(:func:`verify.running.execution.derive_seed`), so the numbers depend on neither the other families,
nor the executor, nor the number of workers.

What is measured, per family: the *wrong decisions* (a ``fails`` on a family whose truth holds, a
false fail; a ``holds`` on one whose truth fails, a false hold; ``inconclusive`` is never wrong), their
rate with an exact binomial (Clopper-Pearson) 95% interval, and the inconclusive rate. Beside it the
family's ``nominal`` level, the rate its rule promises at most. The rule for a family's status:

* ``"at or below nominal"``: the measured rate (point estimate) is at most ``nominal``;
* ``"within noise of nominal"``: the point estimate is above ``nominal`` but the interval's lower
  end is not (the excess is not significant at these many sets);
* ``"above nominal"``: the interval's lower end exceeds ``nominal``: the rule errs more often than it
  promises, a defect of the rule.

A family is ``calibrated`` unless it is ``"above nominal"``; the run is calibrated when every family is
(exit status 0 of ``zeta-verify calibrate``, else 1). For the families whose truth fails and which
have an ``effect``, the *power* (share of correct ``fails``) against the effect size, per claim and
rule, is the power curve.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from verify.cases import BUDGETS
from verify.claims.api import CalibrationFamily
from verify.claims.registry import all_claims, get_claim
from verify.reporting.numbers import format_number
from verify.running.execution import derive_seed, executor, run_tasks
from verify.running.progress import progress_bar
from verify.stats import clopper_pearson

__all__ = [
    "CALIBRATION_SETS",
    "CHUNK",
    "CI_LEVEL",
    "STATUSES",
    "CalibrationResult",
    "FamilyResult",
    "calibrate",
    "calibration_families",
    "family_status",
    "run_family_sets",
    "sets_for",
    "table_markdown",
    "table_rows",
    "table_text",
]

#: Data sets per family at each budget.
CALIBRATION_SETS = {"quick": 40, "standard": 400, "full": 2000}
#: Two-sided level of the Clopper-Pearson intervals.
CI_LEVEL = 0.95
#: A family's status (the module's rule).
STATUSES = ("at or below nominal", "within noise of nominal", "above nominal")
#: Data sets per task sent to a worker.
CHUNK = 25


def sets_for(budget: str | None = None, sets: int | None = None) -> int:
    """The number of data sets per family: ``sets`` when given (a whole number >= 1), else that of
    ``budget`` (:data:`CALIBRATION_SETS`); ValueError naming the argument otherwise."""
    if sets is not None:
        if isinstance(sets, bool) or not isinstance(sets, int | np.integer) or sets < 1:
            raise ValueError(f"sets={sets!r} must be a whole number >= 1")
        return int(sets)
    name = budget or "quick"
    if name not in CALIBRATION_SETS:
        raise ValueError(f"budget={budget!r} must be one of {', '.join(map(repr, CALIBRATION_SETS))}")
    assert set(CALIBRATION_SETS) == set(BUDGETS)
    return CALIBRATION_SETS[name]


def calibration_families(claims: Iterable[str] | None = None) -> list[CalibrationFamily]:
    """The families of ``claims`` (names; default every registered claim with a ``calibration``
    field), in registry order; TypeError when a claim's ``calibration()`` gives something else, and
    ValueError on two families of one claim with the same name."""
    chosen = (
        [c for c in all_claims() if c.calibration is not None] if claims is None else [get_claim(n) for n in claims]
    )
    out: list[CalibrationFamily] = []
    for claim in chosen:
        if claim.calibration is None:
            raise ValueError(f"claims: {claim.name!r} has no calibration families")
        names: set[str] = set()
        for fam in claim.calibration():
            if not isinstance(fam, CalibrationFamily):
                raise TypeError(
                    f"claim {claim.name!r}: calibration() gave {type(fam).__name__}, not a CalibrationFamily"
                )
            if fam.name in names:
                raise ValueError(f"claim {claim.name!r}: two calibration families are named {fam.name!r}")
            names.add(fam.name)
            out.append(fam)
    return out


def _family(claim: str, name: str, imports: Sequence[str]) -> CalibrationFamily:
    for module in imports:
        importlib.import_module(module)
    for fam in get_claim(claim).calibration() or ():  # type: ignore[misc]
        if fam.name == name:
            return fam
    raise ValueError(f"claim {claim!r} has no calibration family {name!r}")


def run_family_sets(claim: str, name: str, start: int, stop: int, seed: int, imports: Sequence[str] = ()) -> list[str]:
    """The verdicts of sets ``start .. stop - 1`` of the family ``(claim, name)`` under ``seed``
    (a worker's task: it finds the family in the registry, after importing ``imports``)."""
    fam = _family(claim, name, imports)
    out = []
    for i in range(start, stop):
        verdict = fam.simulate(np.random.default_rng(derive_seed(seed, claim, name, i)))
        fam.wrong(verdict)  # ValueError on a verdict that is none
        out.append(verdict)
    return out


def family_status(wrong: int, sets: int, nominal: float) -> tuple[float, tuple[float, float], str]:
    """``(rate, (lo, hi), status)`` of ``wrong`` decisions in ``sets`` against ``nominal`` (the
    module's rule; the interval is Clopper-Pearson at :data:`CI_LEVEL`)."""
    rate = wrong / sets if sets else math.nan
    lo, hi = clopper_pearson(wrong, sets, 1 - CI_LEVEL)
    if rate <= nominal:
        status = STATUSES[0]
    elif lo <= nominal:
        status = STATUSES[1]
    else:
        status = STATUSES[2]
    return rate, (lo, hi), status


@dataclass(frozen=True)
class FamilyResult:
    """One family's measured rates (see the module docstring)."""

    claim: str
    family: str
    rule: str
    truth: str
    nominal: float
    sets: int
    counts: dict[str, int]
    wrong: int
    rate: float
    ci: tuple[float, float]
    status: str
    effect: float | None = None
    effect_name: str = ""

    @property
    def calibrated(self) -> bool:
        return self.status != STATUSES[2]

    @property
    def error_kind(self) -> str:
        """``"false fails"`` (truth holds) or ``"false holds"`` (truth fails)."""
        return "false fails" if self.truth == "holds" else "false holds"

    @property
    def inconclusive_rate(self) -> float:
        return self.counts.get("inconclusive", 0) / self.sets

    @property
    def power(self) -> float | None:
        """Share of correct ``fails`` on a family whose truth fails; None otherwise."""
        return self.counts.get("fails", 0) / self.sets if self.truth == "fails" else None

    def to_dict(self) -> dict[str, Any]:
        return {
            "claim": self.claim,
            "family": self.family,
            "rule": self.rule,
            "truth": self.truth,
            "error_kind": self.error_kind,
            "nominal": self.nominal,
            "sets": self.sets,
            "counts": dict(self.counts),
            "wrong": self.wrong,
            "rate": self.rate,
            "ci": list(self.ci),
            "inconclusive_rate": self.inconclusive_rate,
            "status": self.status,
            "calibrated": self.calibrated,
            "effect": self.effect,
            "effect_name": self.effect_name,
            "power": self.power,
        }


@dataclass(frozen=True)
class CalibrationResult:
    """What :func:`calibrate` returns: one :class:`FamilyResult` per family, and the run's settings."""

    families: list[FamilyResult]
    sets: int
    seed: int
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def calibrated(self) -> bool:
        return all(f.calibrated for f in self.families)

    def to_dict(self) -> dict[str, Any]:
        return {
            "calibrated": self.calibrated,
            "sets": self.sets,
            "seed": self.seed,
            "ci_level": CI_LEVEL,
            "families": [f.to_dict() for f in self.families],
            "meta": dict(self.meta),
        }


def _tasks(fams: Sequence[CalibrationFamily], sets: int, seed: int, imports: Sequence[str]):
    for j, fam in enumerate(fams):
        for start in range(0, sets, CHUNK):
            stop = min(sets, start + CHUNK)
            yield (j, start), (fam.claim, fam.name, start, stop, seed, tuple(imports))


def _result(fam: CalibrationFamily, verdicts: list[str]) -> FamilyResult:
    counts = {v: verdicts.count(v) for v in ("holds", "fails", "inconclusive")}
    wrong = sum(1 for v in verdicts if fam.wrong(v))
    rate, ci, status = family_status(wrong, len(verdicts), fam.nominal)
    return FamilyResult(
        claim=fam.claim,
        family=fam.name,
        rule=fam.rule,
        truth=fam.truth,
        nominal=fam.nominal,
        sets=len(verdicts),
        counts=counts,
        wrong=wrong,
        rate=rate,
        ci=ci,
        status=status,
        effect=fam.effect,
        effect_name=fam.effect_name,
    )


def calibrate(
    claims: Iterable[str] | None = None,
    *,
    sets: int | None = None,
    budget: str = "quick",
    seed: int = 0,
    workers: int | None = None,
    imports: Sequence[str] = (),
    progress: bool | None = None,
) -> CalibrationResult:
    """Run every calibration family of ``claims`` (default: every registered claim that has
    families) ``sets`` times (default: :data:`CALIBRATION_SETS` of ``budget``) and measure its
    rates (the module's rule). ``seed``: the root seed (an integer >= 0); ``workers``: processes
    (None or 1: serial; the numbers are the same); ``imports``: modules a worker imports first (ones
    that register claims)."""
    n = sets_for(budget, sets)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed={seed!r} must be a whole number >= 0")
    fams = calibration_families(claims)
    verdicts: dict[tuple[int, int], list[str]] = {}

    with (
        executor(workers) as ex,
        progress_bar(len(fams) * math.ceil(n / CHUNK), "calibration", "task", progress) as bar,
    ):
        for key, out in run_tasks(run_family_sets, _tasks(fams, n, int(seed), imports), ex):
            verdicts[key] = out
            bar.update(1)
    results = []
    for j, fam in enumerate(fams):
        got = [v for start in range(0, n, CHUNK) for v in verdicts[(j, start)]]
        results.append(_result(fam, got))
    return CalibrationResult(results, n, int(seed), {"budget": None if sets is not None else budget})


_COLUMNS = ("claim", "family", "truth", "sets", "wrong", "rate [95% CI]", "nominal", "inconcl.", "power", "status")


def table_rows(doc: dict[str, Any]) -> list[list[str]]:
    """The table's rows (strings, :data:`_COLUMNS` order) of a :meth:`CalibrationResult.to_dict`."""
    rows = []
    for f in doc["families"]:
        lo, hi = f["ci"]
        rows.append(
            [
                f["claim"] + ("" if f["rule"] == "main" else f" ({f['rule']})"),
                f["family"],
                f["truth"],
                str(f["sets"]),
                f"{f['wrong']} {f['error_kind']}",
                f"{format_number(f['rate'], 3)} [{format_number(lo, 3)}, {format_number(hi, 3)}]",
                format_number(f["nominal"], 3),
                format_number(f["inconclusive_rate"], 3),
                "-" if f["power"] is None else format_number(f["power"], 3),
                f["status"],
            ]
        )
    return rows


def table_text(doc: dict[str, Any]) -> str:
    """The terminal table of a :meth:`CalibrationResult.to_dict`, with a last line saying whether
    every family is calibrated."""
    rows = [list(_COLUMNS), *table_rows(doc)]
    widths = [max(len(r[i]) for r in rows) for i in range(len(_COLUMNS))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip() for r in rows]
    bad = [f for f in doc["families"] if not f["calibrated"]]
    tail = (
        "every family is at or below its nominal error rate (within noise)"
        if not bad
        else (
            f"{len(bad)} families above their nominal error rate: "
            + "; ".join(f"{f['claim']}: {f['family']}" for f in bad)
        )
    )
    return "\n".join([*lines, tail])


def table_markdown(doc: dict[str, Any]) -> str:
    """The markdown table of a :meth:`CalibrationResult.to_dict`."""
    out = ["| " + " | ".join(_COLUMNS) + " |", "|" + "---|" * len(_COLUMNS)]
    out += ["| " + " | ".join(c.replace("|", "/") for c in r) + " |" for r in table_rows(doc)]
    return "\n".join(out)
