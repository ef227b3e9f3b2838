"""Reports of a run: tidy CSVs of every curve, the verdict table, report.md (all atomic writes)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from verify.cases import expected_failure
from verify.claims.registry import claim_names, get_claim
from verify.reporting.numbers import format_number
from verify.reporting.plots import plot_case
from verify.reporting.text import md_cell, terminal_text
from verify.running.progress import track
from verify.running.store import atomic_write_text, to_jsonable, write_csv

__all__ = [
    "LEGEND",
    "LEGEND_EXPECTED",
    "LEGEND_STATISTIC",
    "SEARCH_SPACES",
    "expected_fails",
    "legend",
    "md_cell",
    "search_found",
    "search_text",
    "sub_verdict_lines",
    "verdict_rows",
    "verdict_table_text",
    "write_outputs",
]

_ABBR = {"holds": "holds", "fails": "FAILS", "inconclusive": "inconcl."}


def _claims_in(checks: list[dict]) -> list[str]:
    """The claims of ``checks`` in registry order (a claim no longer registered goes last)."""

    present = dict.fromkeys(c["claim"] for c in checks)
    return [cl for cl in claim_names() if cl in present] + [cl for cl in present if cl not in claim_names()]


def _case_order(checks: list[dict]) -> list[str]:
    return list(dict.fromkeys(c["case"]["name"] for c in checks))


def _shown(name: Any) -> str:
    """A case or claim name for the terminal (:func:`verify.reporting.text.terminal_text`, one line)."""
    return terminal_text(name, newlines=False)


def verdict_rows(checks: list[dict]) -> list[dict]:
    return [
        {
            "case": c["case"]["name"],
            "claim": c["claim"],
            "verdict": c["verdict"],
            "verdict_before_holm": c.get("verdict_before_holm", c["verdict"]),
            "statistic": c["statistic"],
            "ci_low": c["ci"][0],
            "ci_high": c["ci"][1],
            "p_fail": c.get("p_fail"),
            "holm_adjusted_p_fail": c.get("holm_adjusted_p_fail"),
            "method": c["details"].get("method"),
            "reason": c["details"].get("reason", ""),
        }
        for c in checks
    ]


def expected_fails(checks: list[dict]) -> list[dict]:
    """The checks of ``checks`` that a built-in case includes on purpose as failing
    (:data:`verify.cases.EXPECTED_FAILURES`), whatever their verdict: ``{"case", "claim",
    "verdict", "reason"}`` each (``meta.expected_failures`` of results.json)."""

    out = []
    for c in checks:
        case = c.get("case")
        if not isinstance(case, dict):
            continue
        reason = expected_failure(case, c.get("claim", ""))
        if reason is not None:
            out.append({"case": case["name"], "claim": c["claim"], "verdict": c["verdict"], "reason": reason})
    return out


def _is_expected(c: dict, expected: set[tuple[str, str]]) -> bool:
    """A ``fails`` that was expected (an expected failure that holds is shown plainly)."""
    return c["verdict"] == "fails" and (c["case"]["name"], c["claim"]) in expected


#: The legend of the verdict table: what a cell's number is, and what ``(expected)`` marks.
LEGEND_STATISTIC = "(number): the claim's statistic (see report.md)"
LEGEND_EXPECTED = "(expected): a built-in case where the bound is known to fail"
LEGEND = f"{LEGEND_STATISTIC}; {LEGEND_EXPECTED}"


def legend(any_expected: bool, *, in_report: bool = False) -> str:
    """The verdict table's legend: the ``(expected)`` part only when a cell is so marked; in report.md
    itself the statistic is explained in each claim's section below the table."""
    first = "(number): the claim's statistic (each claim's section below says which)" if in_report else LEGEND_STATISTIC
    return f"{first}; {LEGEND_EXPECTED}" if any_expected else first


def sub_verdict_lines(checks: list[dict]) -> list[str]:
    """One line per check whose claim has sub-verdicts: ``<claim> on <case>: name: verdict; ...``."""

    known = claim_names()
    lines = []
    for c in checks:
        claim = get_claim(c["claim"]) if c["claim"] in known else None
        if claim is None or claim.sub_verdicts is None:
            continue
        try:
            subs = claim.sub_verdicts(c)
        except (KeyError, TypeError):  # a record without them (an older or partial result)
            continue
        parts = "; ".join(f"{name}: {verdict}" for name, verdict in subs.items())
        lines.append(terminal_text(f"{c['claim']} on {c['case']['name']}: {c['verdict']} ({parts})", newlines=False))
    return lines


def _vector_text(value: object) -> str:
    """A number or a list of numbers at 4 significant digits (``[1e-09, 1, 1e-09]``)."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_number(v) for v in value) + "]"
    return format_number(value)


def _case_text(case: dict) -> str:
    """A searched case in one line, every number at 4 significant digits."""
    return (
        f"p={_vector_text(case['p'])}, prior={_vector_text(case['prior'])}, k={case['k']}, n={_vector_text(case['n'])}"
    )


def _statistic_text(statistic: object) -> str:
    try:
        infinite = float(statistic) == float("inf")  # type: ignore[arg-type]
    except (TypeError, ValueError):
        infinite = False
    note = " (<nu> = 0: nu(D) = 0 for every dataset)" if infinite else ""
    return f"statistic {format_number(statistic)}{note}"


def search_found(s: dict) -> bool:
    """Whether a search record found a violation: the minimal search did, or the maximising search
    or the local refinement reached a case with a positive violation size."""
    worst = s.get("worst") or {}
    return bool(s.get("found")) or (worst.get("violation") is not None and float(worst["violation"]) > 0)


#: What each searched space is, by its smallest n, for the terminal and report.md.
SEARCH_SPACES = {
    2: "n >= 2, every searchable claim",
    3: "n >= 3, the bounds checked at a single n again, without n = 2 (where nu(D) = 0 for every dataset)",
}


def _search_lines(s: dict) -> list[str]:
    """Two lines of one search: what it found (or how many examples held), then the worst case."""
    claim, worst = s["claim"], s.get("worst")
    if s.get("found"):
        first = f"  {claim}: FAILS; minimal case {_case_text(s['counterexample'])}: {_statistic_text(s['statistic'])}"
    else:
        v = s.get("verdicts", {})
        tried = f"{v.get('holds', 0)} held, {v.get('inconclusive', 0)} inconclusive"
        if search_found(s) and worst is not None:
            first = (
                f"  {claim}: FAILS, found by the {worst['found_by']} (the minimal search's {s['max_examples']} "
                f"examples: {tried})"
            )
        else:
            first = f"  {claim}: no violation in {s['max_examples']} examples ({tried}; inconclusive cannot fail)"
    if "worst" not in s:  # a record of a search without its maximising stages
        return [first]
    if worst is None:
        return [first, "      no candidate had a defined violation size (every check was undecided)"]
    what = "worst violation" if float(worst["violation"]) > 0 else "closest case"
    if s.get("found") and worst.get("case") == s.get("counterexample"):
        found_at = "the minimal case"
    else:
        found_at = f"{_case_text(worst['case'])}: {_statistic_text(worst['statistic'])}"
    return [first, f"      {what} ({worst['found_by']}): {found_at}, violation {format_number(worst['violation'])}"]


def search_text(search: list[dict]) -> str:
    """The counterexample search in plain text, for the terminal: one block per searched space
    (:data:`SEARCH_SPACES`), two lines per claim (what the search found, the worst case), numbers at
    4 significant digits, and a summary line that counts the searches that found a violation;
    empty when no search ran. The full records are in results.json and report.md."""
    if not search:
        return ""
    lines = ["counterexample search (exact checks; minimal case shrunk, then the worst case found):"]
    spaces = sorted({int(s["space"].get("min_n", 2)) for s in search})
    for min_n in spaces:
        lines.append(f" searched space {SEARCH_SPACES.get(min_n, f'n >= {min_n}')}:")
        for s in search:
            if int(s["space"].get("min_n", 2)) == min_n:
                lines += [terminal_text(line, newlines=False) for line in _search_lines(s)]
    found = [s for s in search if search_found(s)]
    where = ", ".join(f"{terminal_text(s['claim'], newlines=False)} (n >= {s['space'].get('min_n', 2)})" for s in found)
    lines.append(f"search: {len(found)} of {len(search)} searches found a violation" + (f": {where}" if found else ""))
    return "\n".join(lines)


def verdict_table_text(checks: list[dict]) -> str:
    """A plain-text table: one row per case, one column per claim, a legend and a summary line.

    A ``fails`` of a built-in case that is included on purpose (:data:`verify.cases.EXPECTED_FAILURES`)
    reads ``FAILS (expected)``; the summary line counts them."""
    claims = _claims_in(checks)
    names = _case_order(checks)
    table = {(c["case"]["name"], c["claim"]): c for c in checks}
    expected = {(e["case"], e["claim"]) for e in expected_fails(checks)}

    def cell(c: dict | None) -> str:
        if c is None:
            return "-"
        mark = " (expected)" if _is_expected(c, expected) else ""
        return f"{_ABBR[c['verdict']]}{mark} ({format_number(c['statistic'], 3)})"

    cells = {(n, cl): cell(table.get((n, cl))) for n in names for cl in claims}
    widths = {cl: max([22] + [len(cells[(n, cl)]) for n in names]) for cl in claims}
    shown = {n: _shown(n) for n in names}
    w0 = max([4] + [len(shown[n]) for n in names])
    head = "case".ljust(w0) + "  " + "  ".join(_shown(cl).ljust(widths[cl]) for cl in claims)
    lines = [head, "-" * len(head)]
    for n in names:
        lines.append(shown[n].ljust(w0) + "  " + "  ".join(cells[(n, cl)].ljust(widths[cl]) for cl in claims))
    counts = {v: sum(c["verdict"] == v for c in checks) for v in ("holds", "fails", "inconclusive")}
    n_expected = sum(_is_expected(c, expected) for c in checks)
    fails = f"{counts['fails']} fails" + (f" ({n_expected} expected)" if n_expected else "")
    lines += sub_verdict_lines(checks)
    lines.append(legend(n_expected > 0))
    lines.append(f"{len(checks)} checks: {counts['holds']} holds, {fails}, {counts['inconclusive']} inconclusive")
    return "\n".join(lines)


def _markdown(checks: list[dict], meta: dict, search: list[dict], plot_paths: dict[str, dict], out: Path) -> str:
    L = ["# zeta-verify report", ""]
    L.append(
        f"- budget: **{meta['budget']['name']}**, seed {meta['seed']}, {meta['n_cases']} case(s) "
        f"({meta['n_cases_resumed']} resumed), wall time {format_number(meta.get('wall_time_s'), 3)} s"
    )
    L.append(f"- family-wise level {meta['alpha_familywise']} ({meta['multiple_testing']}); {meta['mc_retry']}")
    L.append("- versions: " + ", ".join(f"{k} {v}" for k, v in meta["versions"].items() if k != "platform"))
    L.append("")
    L.append("## Verdicts")
    L.append("")
    claims = _claims_in(checks)
    L.append("| case | " + " | ".join(md_cell(cl) for cl in claims) + " |")
    L.append("|---|" + "---|" * len(claims))
    table = {(c["case"]["name"], c["claim"]): c for c in checks}
    expected_list = expected_fails(checks)
    expected = {(e["case"], e["claim"]) for e in expected_list}
    for n in _case_order(checks):
        cells = []
        for cl in claims:
            c = table.get((n, cl))
            if c is None:
                cells.append("-")
                continue
            verdict = "**fails**" if c["verdict"] == "fails" else c["verdict"]
            mark = " (expected)" if _is_expected(c, expected) else ""
            cells.append(f"{verdict}{mark} ({format_number(c['statistic'], 3)})")
        L.append(f"| {md_cell(n)} | " + " | ".join(cells) + " |")
    L.append("")
    subs = sub_verdict_lines(checks)
    L += [f"- {md_cell(line)}" for line in subs] + ([""] if subs else [])
    L.append(legend(any(_is_expected(c, expected) for c in checks), in_report=True) + ".")
    L.append("")
    seen = [e for e in expected_list if e["verdict"] == "fails"]
    if seen:
        L.append("Expected failures (built-in cases where the bound is known not to hold):")
        L.append("")
        for e in seen:
            L.append(f"- **{md_cell(e['claim'])}** on {md_cell(e['case'])}: {md_cell(e['reason'])}.")
        L.append("")

    for cl in claims:
        claim = get_claim(cl) if cl in claim_names() else None
        L.append(f"## {cl}")
        L.append("")
        if claim is not None:
            L.append(f"{claim.statement}.")
            L.append("")
            L.append(f"Statistic: {claim.statistic}.")
        L.append("")
        L.append("| case | verdict | statistic | CI | method | note |")
        L.append("|---|---|---|---|---|---|")
        for c in checks:
            if c["claim"] != cl:
                continue
            d = c["details"]
            note = d.get("reason", "")
            if claim is not None and claim.report_note is not None:
                note += claim.report_note(c)
            L.append(
                f"| {md_cell(c['case']['name'])} | {c['verdict']} | {format_number(c['statistic'])} | "
                f"[{format_number(c['ci'][0])}, {format_number(c['ci'][1])}] | {md_cell(d.get('method'))} | "
                f"{md_cell(note.strip())} |"
            )
        L.append("")
    L.append("## Counterexamples in the cases")
    L.append("")
    fails = [c for c in checks if c["verdict"] == "fails" and c.get("counterexample")]
    if not fails:
        L.append("No check failed.")
    for c in fails:
        L.append(f"- **{c['claim']}** on {md_cell(c['case']['name'])}: `{to_jsonable(c['counterexample'])}`")
    L.append("")
    L.append("## Counterexample search (hypothesis, exact oracle, shrunk)")
    L.append("")
    if not search:
        L.append("Not run (budget without search, or disabled).")
    for s in search:
        if s["found"]:
            L.append(
                f"- **{s['claim']}** (n >= {s['space'].get('min_n', 2)}): minimal violation found: {s['summary']} "
                f"({s['evaluations']} evaluations)."
            )
        else:
            v = s.get("verdicts", {})
            L.append(
                f"- **{s['claim']}** (n >= {s['space'].get('min_n', 2)}): no violation in "
                f"{s['max_examples']} examples over {s['space']} ({s['evaluations']} evaluations: "
                f"{v.get('holds', '?')} held, {v.get('inconclusive', '?')} inconclusive, which could not fail)."
            )
        if "worst_summary" in s:
            ws = s.get("worst_search", {})
            L.append(
                f"  - worst case (hypothesis.target on the violation size, then a local refinement: "
                f"{ws.get('evaluations', '?')} + {ws.get('refinement_evaluations', 0)} more evaluations): "
                f"{s['worst_summary']}; violation size: {ws.get('violation_size', '?')}."
            )
    L.append("")
    L.append("## Plots")
    L.append("")
    for name, kinds in plot_paths.items():
        links = ", ".join(
            f"{k}: {p}" if p.startswith("not drawn") else f"[{k}]({Path(p).relative_to(out).as_posix()})"
            for k, p in kinds.items()
        )
        L.append(f"- {name}: {links}")
    L.append("")
    L.append("## Data")
    L.append("")
    L.append(
        "`results.json` (all checks with details), `curves/*.csv` (tidy tables of every curve), "
        "`verdicts.csv`, `cases/*.json` (one file per finished case, used by `--resume`)."
    )
    return "\n".join(L) + "\n"


def write_outputs(
    out: Path,
    checks: list[dict],
    meta: dict,
    search: list[dict],
    *,
    plots: bool = True,
    plot_paths: dict[str, dict] | None = None,
    plot_format: str = "png",
    dpi: int = 150,
) -> None:
    """curves/*.csv, verdicts.csv, plots/*.{png,pdf,svg} and report.md (results.json is written by the runner).

    ``plot_paths`` (case name -> {kind: path}) when the plots were already drawn (the runner draws
    them on its executor); else they are drawn here when ``plots``.
    """
    out = Path(out)
    curves: dict[str, list[dict]] = {}
    for c in checks:
        for name, rows in c["details"].get("curves", {}).items():
            for r in rows:
                curves.setdefault(name, []).append({"case": c["case"]["name"], **r})
    (out / "curves").mkdir(exist_ok=True)
    for name, rows in curves.items():
        write_csv(out / "curves" / f"{name}.csv", rows)
    write_csv(out / "verdicts.csv", verdict_rows(checks))
    if search:
        write_csv(
            out / "search.csv",
            [
                {
                    "claim": s["claim"],
                    "min_n": s["space"].get("min_n", 2),
                    "found": s["found"],
                    "max_examples": s["max_examples"],
                    "evaluations": s["evaluations"],
                    "summary": s["summary"],
                    "worst_violation": (s.get("worst") or {}).get("violation", ""),
                    "worst_statistic": (s.get("worst") or {}).get("statistic", ""),
                    "worst_summary": s.get("worst_summary", ""),
                }
                for s in search
            ],
        )
    if plot_paths is not None:
        plots = False
    else:
        plot_paths = {}
    if plots:
        by_case: dict[str, list[dict]] = {}
        for c in checks:
            by_case.setdefault(c.get("case_key", c["case"]["name"]), []).append(c)

        for key, cs in track(list(by_case.items()), desc="plots", unit="case"):
            plot_paths[cs[0]["case"]["name"]] = plot_case(cs, out / "plots", key, plot_format, dpi)
    # files of an earlier run in the same folder that this run did not produce would be mistaken
    # for its own: remove stale curves and plots (only *.csv in curves/, *.png|pdf|svg in plots/)
    keep_csv = {f"{name}.csv" for name in curves}
    for f in (out / "curves").glob("*.csv"):
        if f.name not in keep_csv:
            f.unlink(missing_ok=True)
    keep_fig = {Path(v).name for kinds in plot_paths.values() for v in kinds.values() if not v.startswith("not drawn")}
    if (out / "plots").is_dir():
        for f in (out / "plots").iterdir():
            if f.suffix in (".png", ".pdf", ".svg") and f.name not in keep_fig:
                f.unlink(missing_ok=True)
    if not search and (out / "search.csv").exists():
        (out / "search.csv").unlink(missing_ok=True)
    atomic_write_text(out / "report.md", _markdown(checks, meta, search, plot_paths, out))
