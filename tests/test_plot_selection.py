"""Which figures a run draws (verify.running.plot_selection), the shared mathtext parser and
figures built without drawing (verify.figures.render), and the search's shared exact samples."""

from __future__ import annotations

import copy

import pytest
from golden import load_golden

from verify.cases import Case, get_budget
from verify.claims.registry import get_claim
from verify.figures.render import figure_bytes, figures_not_rendered, pyplot
from verify.running.plot_selection import (
    ATTENTION_VERDICTS,
    check_plot_selection,
    needs_a_look,
    on_demand_note,
    render_selected,
)
from verify.search import _exact_budget, _SharedExact


def _cases() -> dict[str, list[dict]]:
    by: dict[str, list[dict]] = {}
    for c in load_golden()["checks"]:
        by.setdefault(c["case_key"], []).append(c)
    return by


def _renamed(checks: list[dict]) -> list[dict]:
    """The checks of a case under another name: a case file's own case, whose failures nobody expects."""
    out = copy.deepcopy(checks)
    for c in out:
        c["case"]["name"] = "own-" + c["case"]["name"]
    return out


def test_attention_draws_only_the_figures_of_failing_checks_the_same_bytes_as_all():
    by = _cases()
    expected = next(cs for cs in by.values() if any(c["verdict"] == "fails" for c in cs))
    failing = _renamed(expected)
    holding = next(cs for cs in by.values() if all(c["verdict"] not in ATTENTION_VERDICTS for c in cs))
    assert any(needs_a_look(c) for c in failing) and not any(needs_a_look(c) for c in holding)
    every, left_all = render_selected(failing, "png", 50, "all")
    some, left = render_selected(failing, "png", 50, "attention")
    assert left_all == 0 and some and set(some) < set(every)
    assert left == len(every) - len(some)
    for kind, data in some.items():  # the same picture as with "all"
        assert data == every[kind]
    none, left_none = render_selected(holding, "png", 50, "attention")
    assert none == {} and left_none == len(render_selected(holding, "png", 50, "all")[0])


def test_attention_leaves_the_built_in_table_s_expected_failures_to_plot():
    """A built-in case's expected failure is a known result: its figures are drawn on demand; the
    same failure on a case of one's own is drawn."""
    by = _cases()
    expected = [cs for cs in by.values() if any(c["verdict"] == "fails" for c in cs)]
    assert expected
    for cs in expected:
        fails = [c for c in cs if c["verdict"] == "fails"]
        assert not any(needs_a_look(c) for c in fails)
        assert all(needs_a_look(c) for c in _renamed(fails))
        if not any(needs_a_look(c) for c in cs):
            drawn, left = render_selected(cs, "png", 50, "attention")
            assert drawn == {} and left > 0


def test_a_bad_selection_is_refused_by_name():
    with pytest.raises(ValueError, match="plot_selection='some' must be one of all, attention"):
        check_plot_selection("some")
    with pytest.raises(ValueError, match="--plots=3"):
        check_plot_selection(3, "--plots")
    with pytest.raises(ValueError, match="plot_selection='x'"):
        render_selected([], selection="x")


def test_the_note_names_the_count_and_the_command():
    assert on_demand_note(21, "zeta-report").startswith("21 more figures: zeta-verify plot zeta-report")
    assert on_demand_note(4, "r", short=True) == "4 more figures: zeta-verify plot r"


def test_figures_not_rendered_close_without_drawing_and_renderers_share_one_parser():
    plt = pyplot()
    fig, ax = plt.subplots()
    ax.set_title(r"$10^{2}$")
    with figures_not_rendered():
        assert figure_bytes(fig) == b""
    assert not plt.fignum_exists(fig.number)
    from matplotlib.backends.backend_agg import RendererAgg

    assert RendererAgg(10, 10, 72).mathtext_parser is RendererAgg(20, 20, 100).mathtext_parser
    fig2, ax2 = plt.subplots()
    ax2.set_title(r"$10^{2}$")
    assert figure_bytes(fig2)[:4] == b"\x89PNG"


def test_shared_exact_samples_change_no_result_and_are_computed_once(monkeypatch):
    import verify.samplers as samplers

    budget = _exact_budget(get_budget("quick"))
    calls = []
    real = samplers.exact_sample
    monkeypatch.setattr(samplers, "exact_sample", lambda case, n, **kw: calls.append(n) or real(case, n, **kw))
    a = Case("search-x", p=(0.3, 0.7), prior=0.37, k=1, n=(5,))
    b = Case("search-y", p=(0.3, 0.7), prior=0.37, k=1, n=(5,))
    names = ("eq11", "eq12")
    plain = [get_claim(c).check(a, budget=budget, rng=0).to_dict() for c in names]
    n_plain = len(calls)
    shared = [
        get_claim(c).check(case, budget=budget, cache=_SharedExact(case, budget, 0)).to_dict()
        for c, case in zip(names, (a, b))
    ]
    assert [s["statistic"] for s in shared] == [p["statistic"] for p in plain]
    assert [s["verdict"] for s in shared] == [p["verdict"] for p in plain]
    assert len(calls) - n_plain <= 1  # the second claim reused the first one's enumeration


def _built_kinds(figures, by: dict) -> set[str]:
    try:
        with figures_not_rendered():
            return set(figures(by))
    except Exception:
        pyplot().close("all")
        return set()


def _malformed(cs: list[dict]):
    """Variants of a case's checks whose figures cannot be built: no details, no curves, a curve
    missing, rows missing a field."""
    import copy

    for i in range(len(cs)):
        for how in ("no details", "no curves", "no curve", "bad rows"):
            bad = copy.deepcopy(cs)
            chk = bad[i]
            if how == "no details":
                chk.pop("details", None)
            elif how == "no curves":
                chk["details"] = {k: v for k, v in chk["details"].items() if k != "curves"}
            elif how == "no curve":
                chk["details"]["curves"] = {}
            else:
                chk["details"]["curves"] = {k: [{"x": 1}] for k in chk["details"].get("curves", {})}
            yield bad


def _compare_declared_with_built(variants: list[list[dict]]) -> int:
    from verify.claims.registry import all_claims
    from verify.figures.render import declared_kinds

    declaring = [cl for cl in all_claims() if hasattr(getattr(cl.figures, "func", cl.figures), "figure_kinds")]
    assert len(declaring) >= 5  # every built-in lemma claim that draws (the saboteur: none declared)
    compared = 0
    for cs in variants:
        by = {c["claim"]: c for c in cs}
        for cl in declaring:
            if cl.name not in by:
                continue
            for given in (by, {cl.name: by[cl.name]}):
                try:
                    declared = declared_kinds(cl.figures, given)
                except Exception:
                    declared = set()
                assert declared == _built_kinds(cl.figures, given), (cl.name, sorted(given))
                compared += 1
    return compared


def test_the_kinds_a_figures_function_declares_are_those_its_figures_are_built_for():
    first = next(iter(_cases().values()))
    bad = list(_malformed(first))
    assert _compare_declared_with_built([first, bad[2], bad[-1]]) >= 20


@pytest.mark.full
def test_the_declared_kinds_match_the_built_ones_on_every_golden_case_and_malformed_checks():
    by_case = _cases()
    variants = list(by_case.values()) + [bad for cs in list(by_case.values())[:2] for bad in _malformed(cs)]
    assert _compare_declared_with_built(variants) > 100
