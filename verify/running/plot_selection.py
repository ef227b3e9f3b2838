"""Which figures a run draws: all of them, or only those of the checks that need a look.

Drawing is most of a quick run's cost (a figure costs about ten times what its check costs), and a
researcher opens the figures of the checks that failed or could not decide first. With
``plot_selection="attention"`` (the default of ``zeta-verify lemmas``) a case draws only the
figures of its checks that need a look (:func:`needs_a_look`: verdict ``fails`` or
``inconclusive``, except a built-in case's expected failure, a known result that
docs/verdicts.md lists) (each the same picture, in the same file, as with ``"all"``); every other
figure is left to ``zeta-verify plot RUN_DIR``, which draws them all from results.json, and the
run says how many it left.

Which figure a claim's check belongs to is read from what its ``figures`` function declares
(:func:`verify.figures.render.draws_kinds`: the built-in claims' do), so that only the figures drawn
are built; for a function that declares nothing it is learnt by building its figures without
drawing them (:func:`verify.figures.render.figures_not_rendered`, about 15 ms a figure). A claim's
``figures`` given its own check alone shows which kinds are its own (eq. 11's variance figure is
drawn by eq. 12's function when both were checked), and each claim's ``figures`` given every check
of the case shows which claim draws which kind.
"""

from __future__ import annotations

from verify.cases import expected_failure
from verify.claims.registry import all_claims
from verify.figures.render import declared_kinds, figures_not_rendered, pyplot, render_settings
from verify.reporting.plots import render_case

__all__ = [
    "ATTENTION_VERDICTS",
    "PLOT_SELECTIONS",
    "check_plot_selection",
    "needs_a_look",
    "on_demand_note",
    "render_selected",
]

#: ``all``: every figure; ``attention``: only the figures of the checks with a verdict in :data:`ATTENTION_VERDICTS`
PLOT_SELECTIONS = ("all", "attention")
#: the verdicts whose figures ``attention`` draws
ATTENTION_VERDICTS = ("fails", "inconclusive")


def check_plot_selection(selection, name: str = "plot_selection") -> str:
    """``selection`` if it is one of :data:`PLOT_SELECTIONS`; ValueError naming ``name`` otherwise."""
    if not isinstance(selection, str) or selection not in PLOT_SELECTIONS:
        raise ValueError(f"{name}={selection!r} must be one of {', '.join(PLOT_SELECTIONS)}")
    return selection


def needs_a_look(check: dict) -> bool:
    """Whether ``attention`` draws the figures of ``check`` (a check record): its verdict is in
    :data:`ATTENTION_VERDICTS` and it is not a ``fails`` that a built-in case expects
    (:func:`verify.cases.expected_failure`: a case file's own cases never are)."""
    verdict = check.get("verdict")
    if verdict not in ATTENTION_VERDICTS:
        return False
    return not (verdict == "fails" and expected_failure(check.get("case") or {}, check.get("claim", "")) is not None)


def _kinds(figures, by: dict) -> set[str]:
    """The kinds ``figures(by)`` makes: as it declares them, else built and not drawn (none when it
    raises: it is not drawn)."""
    try:
        declared = declared_kinds(figures, by)
        if declared is not None:
            return declared
        with figures_not_rendered():
            return set(figures(by))
    except Exception:
        pyplot().close("all")
        return set()


def render_selected(
    case_checks: list[dict], plot_format: str = "png", dpi: int = 150, selection: str = "all"
) -> tuple[dict[str, bytes | str], int]:
    """The figures of one case that ``selection`` draws, as :func:`~verify.reporting.plots.render_case`
    gives them (``{kind: bytes or "not drawn: ..."}``), and how many of the case's figures it left out."""
    if check_plot_selection(selection) == "all":
        return render_case(case_checks, plot_format, dpi), 0
    by = {c["claim"]: c for c in case_checks}
    drawing = [cl for cl in all_claims() if cl.name in by and cl.figures is not None]
    kinds = {cl.name: _kinds(cl.figures, by) for cl in drawing}
    wanted: set[str] = set()
    for cl in drawing:
        if needs_a_look(by[cl.name]):
            wanted |= _kinds(cl.figures, {cl.name: by[cl.name]})
    out: dict[str, bytes | str] = {}
    if not wanted:  # nothing to draw: matplotlib is not even imported
        return out, len(set().union(*kinds.values()))
    with render_settings(plot_format, dpi):
        for cl in drawing:
            if cl.figures is None or not kinds[cl.name] & wanted:
                continue
            try:
                out.update(cl.figures(by))
            except Exception as exc:  # as render_case: a figure that cannot be drawn never stops the run
                pyplot().close("all")
                out[cl.name] = f"not drawn: {type(exc).__name__}: {exc}"
    left = set().union(*kinds.values()) - set(out)
    return out, len(left)


def on_demand_note(n_left: int, run_dir: str, short: bool = False) -> str:
    """The line a run prints about the figures it left to ``zeta-verify plot`` (``short``: the
    entry of one case in report.md)."""
    if short:
        return f"{n_left} more figures: zeta-verify plot {run_dir}"
    return (
        f"{n_left} more figures: zeta-verify plot {run_dir} draws every figure into {run_dir}/plots "
        "(--out DIR for another folder)"
    )
