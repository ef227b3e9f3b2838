"""``zeta-verify experiments``: reproduce the paper's Figure 1 (experiments 1-3) and score its claims.

``verify/cli.py`` dispatches the subcommand to :func:`configure_parser` and :func:`run`. Bad input
raises ``ValueError``/``TypeError`` with a one-line message (the top-level command prints it and
exits 2).

Outputs in ``--out``:

* ``results.json`` -- ``{"meta": {...}, "experiments": {"1": {...}, ...}}`` (schema in
  :func:`run`'s docstring and docs/outputs.md), strict JSON;
* ``curves.csv`` (tidy: experiment, agent, metric, step, mean, std, stderr, runs),
  ``final_errors.csv`` (per run), ``claims.csv`` (per claim and agent);
* ``figure1_model_error.png`` and ``figure1_agent_error.png`` (the mean over runs with a 95 %
  bootstrap interval of the mean, clipped to [0, |V*(s_I)|], one panel per experiment),
  ``final_errors.png`` (each run's final error with the tolerance lines), ``environment.png``;
  ``.pdf`` or ``.svg`` with ``--format``, at ``--dpi``;
* ``report.md`` -- the paper's Section 4 claims with the measured numbers and a verdict each;
* ``tasks/<experiment>-<agent>.json`` -- each (experiment, agent) result, written atomically as
  it finishes, with the settings it was computed for. An interrupted run (Ctrl-C, SIGTERM) keeps
  them; ``--resume`` reuses those whose settings match and runs only the rest.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from verify.claims.experiment_specs import EXPERIMENTS, FIGURES, get_experiment
from verify.claims.experiments import (
    EXACT_TOL,
    REPLICATION_PROVENANCE,
    TOLERANCE_FRACTIONS,
    claims_rule,
    compare_published,
    evaluate_claims,
    robust_claims,
    tolerance_sensitivity,
)
from verify.claims.registry import Claim, all_claims
from verify.cli import add_out_option, add_progress_option, nonempty
from verify.figures.render import DEFAULT_DPI as FIGURE_DPI
from verify.figures.render import DPI_RANGE, PLOT_FORMATS, check_plot_options
from verify.reporting.experiment_plots import plot_environment, plot_final_errors, plot_panels
from verify.reporting.numbers import format_number
from verify.running.execution import LOCAL_DASK_WORKERS, executor, sigterm_as_interrupt
from verify.running.store import (
    TaskStore,
    atomic_write_json,
    atomic_write_text,
    ensure_out_dir,
    from_jsonable,
    holding_out_locks,
    run_meta,
    run_stored,
    to_jsonable,
    write_csv,
)
from zeta_theory.rl.agents import AGENT_NAMES, BEB_MODELS, TIE_RULES
from zeta_theory.rl.engine import ENGINES
from zeta_theory.rl.experiments import (
    AGENT_PARAMS,
    MAX_STEPS,
    REPLICATION_PRESET,
    WRONG_PRIORS,
    ExperimentConfig,
    run_one,
    summarize,
)
from zeta_theory.rl.gridworld import (
    DEFAULT_INSTANCE_SEED,
    DEFAULT_READING,
    GAMMA,
    READINGS,
    has_property,
    load_instance,
    make_gridworld,
    most_likely_path,
    path_states,
    row_entropy_report,
)
from zeta_theory.validation import check_int

__all__ = [
    "DEFAULT_STEPS",
    "INTERRUPT_HINT",
    "MAX_RUNS",
    "METRICS",
    "MIN_DECISIVE_RUNS",
    "PAPER_METRIC",
    "TASK_ORDER",
    "TERMINAL_FLAG_FLOOR",
    "ExperimentPlan",
    "Tables",
    "TaskOutcome",
    "Verdicts",
    "build_meta",
    "configure_parser",
    "decide",
    "draw_figures",
    "exploratory_reasons",
    "overall_line",
    "parse_plan",
    "plan_tasks",
    "print_summary",
    "run",
    "run_planned_tasks",
    "summarise",
    "terminal_flags",
    "write_results",
]

#: printed by the command line when a run is interrupted
INTERRUPT_HINT = "finished (experiment, agent) tasks are saved under --out/tasks, rerun with --resume"

METRICS = {"model_error": "greedy policy of the learned model", "agent_error": "the agent's own acting policy"}
#: the metric of the paper's Figure 1 (its panels are the figure a run draws by default)
PAPER_METRIC = "model_error"

#: below these sizes a run is exploratory: too small to decide the paper's claims
MIN_DECISIVE_RUNS = 10
DEFAULT_STEPS = 3000


def exploratory_reasons(runs: int, steps: int) -> list[str]:
    """Why a run of ``runs`` x ``steps`` is too small to decide the claims (empty when it is not):
    fewer than :data:`MIN_DECISIVE_RUNS` runs, or fewer steps than experiment 3's default change
    step or than the default length :data:`DEFAULT_STEPS`."""
    reasons = []
    if runs < MIN_DECISIVE_RUNS:
        reasons.append(f"{runs} runs < {MIN_DECISIVE_RUNS}")
    change_default = ExperimentConfig().change_at
    if steps < change_default:
        reasons.append(f"{steps} steps < experiment 3's default change step {change_default}")
    if steps < DEFAULT_STEPS:
        reasons.append(f"{steps} steps < the default length {DEFAULT_STEPS}")
    return reasons


def _add_setting_options(parser: argparse.ArgumentParser) -> None:
    """The options of what is run: experiments, sizes, seeds, instance and the readings."""
    parser.add_argument(
        "--experiment",
        default="all",
        choices=[*(str(spec.number) for spec in EXPERIMENTS), "all"],
        help="which experiment to run (default: all)",
    )
    parser.add_argument("--runs", type=int, default=20, help="independent runs per agent (default 20)")
    parser.add_argument("--steps", type=int, default=3000, help="steps per run (default 3000)")
    parser.add_argument("--seed", type=int, default=0, help="root seed of the agents' and environment's noise")
    parser.add_argument(
        "--instance",
        default=None,
        metavar="FILE.npz",
        help="run on this MDP (npz with T (S,A,S), R (S,) or (S,A), optional start) "
        "instead of the default grid-world instance",
    )
    parser.add_argument(
        "--instance-seed",
        type=int,
        default=DEFAULT_INSTANCE_SEED,
        help=f"seed of the grid-world instance (default {DEFAULT_INSTANCE_SEED}); ignored with --instance",
    )
    parser.add_argument(
        "--reading",
        default=DEFAULT_READING,
        choices=sorted(READINGS),
        help="concentration reading for the grid-world instance (default %(default)s)",
    )
    parser.add_argument(
        "--record-every",
        type=int,
        default=None,
        help="metric stride in steps (default 10; 50 with --preset replication)",
    )
    parser.add_argument(
        "--change",
        default="one",
        choices=["one", "all"],
        help="experiment 3: permute one optimal-path state (the paper) or all of them",
    )
    parser.add_argument(
        "--wrong-prior",
        default=None,
        choices=list(WRONG_PRIORS),
        help="experiment 2's reading: R-MAX's and BEB's random pseudo-counts on every successor (default, "
        "the paper's words), only on the successors the true model can reach (support), or the published "
        "replication's random R-MAX thresholds without pseudo-counts (thresholds; --preset replication)",
    )
    parser.add_argument(
        "--prior-support",
        default=None,
        choices=["all", "support"],
        help="former name of --wrong-prior every|support",
    )
    parser.add_argument(
        "--preset",
        default=None,
        choices=["replication"],
        help="the published replication's settings and readings (wrong prior as thresholds, metric every 50 "
        "steps and its last-500-steps window, its change set, negative zeta floored at 0.001); report.md "
        "compares its published numbers with ours. Options given explicitly win.",
    )


def configure_parser(parser: argparse.ArgumentParser) -> None:
    """Add the ``experiments`` options to ``parser``."""
    _add_setting_options(parser)
    parser.add_argument(
        "--replan-every",
        type=int,
        default=None,
        help="recompute the acting policy every N steps (default: ExperimentConfig's)",
    )
    parser.add_argument(
        "--planner",
        default="pi",
        choices=["pi", "reference", "vi", "pi-numpy"],
        help="pi: exact policy iteration kept up to date incrementally (default; its engine is --engine's), "
        "reference: warm-started policy iteration re-run at every plan (the test oracle: same decisions, "
        "slower), vi: value iteration; pi-numpy: deprecated, use --planner pi --engine python",
    )
    parser.add_argument(
        "--ties",
        default=None,
        choices=list(TIE_RULES),
        help="how greedy policies pick among tied actions: keep the previous action (default; exact policy "
        "iteration's rule), the first tied action, or one at random (--preset replication); other than keep "
        "runs in python",
    )
    parser.add_argument(
        "--beb-model",
        default=None,
        choices=list(BEB_MODELS),
        help="BEB plans on the posterior mean (default) or on rows drawn from the Dirichlet posterior after "
        "each visit (sample; --preset replication); sample runs in python",
    )
    parser.add_argument(
        "--engine",
        default="auto",
        choices=list(ENGINES),
        help="compiled: whole runs in numba (the paper's agents with the pi planner; needs numba); python: one "
        "lockstep step at a time (the reference); auto (default): compiled where it applies. The same runs either way",
    )
    _add_execution_options(parser)
    _add_figure_options(parser)


def _add_figure_options(parser: argparse.ArgumentParser) -> None:
    """``--all-plots``, and ``--format`` and ``--dpi`` of every figure the command writes."""
    parser.add_argument(
        "--all-plots",
        action="store_true",
        help="also draw the secondary figures (figure1_agent_error, final_errors, performance_profile, environment); "
        "by default only the paper's Figure 1 (figure1_model_error) is drawn and the run prints the command that "
        "draws the others from its saved tasks",
    )
    parser.add_argument(
        "--format",
        dest="plot_format",
        default="png",
        metavar="|".join(PLOT_FORMATS),
        help="file type of every figure (default png; the extension follows)",
    )
    parser.add_argument(
        "--dpi",
        type=int,
        default=FIGURE_DPI,
        metavar="N",
        help=f"resolution of every figure, {DPI_RANGE[0]} to {DPI_RANGE[1]} (default {FIGURE_DPI})",
    )


def _add_execution_options(parser: argparse.ArgumentParser) -> None:
    """The options of where and how the tasks run: output folder, progress, resume, executor."""
    add_out_option(parser, "experiments-out")
    add_progress_option(parser)
    parser.add_argument(
        "--resume",
        action="store_true",
        help="reuse the (experiment, agent) results already in --out/tasks computed with the same settings",
    )
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--workers", type=int, default=None, help="worker processes (default 1: serial)")
    group.add_argument(
        "--dask",
        type=nonempty("--dask"),
        default=None,
        metavar="ADDRESS|local",
        help="run the tasks on a dask.distributed scheduler, or a local cluster",
    )


def _task(cfg_dict: dict, mdp, agent: str, seed: int, params: dict | None = None) -> dict:
    cfg = ExperimentConfig(**cfg_dict)
    return run_one(cfg, mdp, agent, seed, params)


_ARRAYS = {"steps": np.int64, "model_error": np.float64, "agent_error": np.float64, "v_star": np.float64}


def _config_dict(cfg: ExperimentConfig) -> dict:
    """An experiment's settings as saved, without its engine (the engines step the same runs:
    results of either are the same)."""
    return {k: v for k, v in asdict(cfg).items() if k != "engine"}


def _task_settings(cfg: ExperimentConfig, mdp, agent: str, seed: int, params: dict | None = None) -> dict:
    """What a task's result depends on (a resumed result must match all of it; the store adds
    the package version)."""
    h = hashlib.sha256()
    for x in (mdp.T, mdp.R, np.asarray(mdp.start)):
        h.update(np.ascontiguousarray(x, dtype=np.float64).tobytes())
    return to_jsonable(
        {
            "config": _config_dict(cfg),
            "agent": agent,
            "seed": seed,
            "instance_sha256": h.hexdigest(),
            "instance_meta": mdp.meta,
            "agent_params": {**AGENT_PARAMS[agent], **((params or {}).get(agent, {}))},
        }
    )


def _decode_task(doc: Any) -> dict | None:
    """A saved task result with its curves as arrays (its schema check): None, or a
    KeyError/TypeError/ValueError, when it lacks a field or its curves have the wrong shape."""
    if not isinstance(doc, dict):
        return None
    res = from_jsonable(doc)
    for k, dtype in _ARRAYS.items():
        res[k] = np.asarray(res[k], dtype=dtype)
    K = res["steps"].shape
    if len(K) != 1 or any(res[k].ndim != 2 or res[k].shape[1:] != K for k in _ARRAYS if k != "steps"):
        raise ValueError(f"curves of shapes {[res[k].shape for k in _ARRAYS]} are not (runs, records)")
    if len({res[k].shape for k in _ARRAYS if k != "steps"}) != 1:
        raise ValueError("curves of different numbers of runs")
    number = (int, float)
    if not (
        isinstance(res["params"], dict)
        and isinstance(res["seconds"], number)
        and isinstance(res["cpu_seconds"], number)
        and isinstance(res["n_plans"], int | list)
        and (res["changed_states"] is None or isinstance(res["changed_states"], list))
    ):
        raise ValueError("params, seconds, cpu_seconds, n_plans or changed_states of the wrong type")
    return res


#: upper bound of --runs (every run holds its own (S, A, S) model; a million is far past any use)
MAX_RUNS = 1_000_000


def _available_memory() -> int | None:
    """Bytes of memory available to new work: MemAvailable (free memory plus reclaimable cache) on
    Linux, else the free physical pages, else None."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not on this platform
        return None


def _check_memory(runs, steps, record_every, mdp, workers):
    """A ValueError when the tasks running at once would need more memory than is available
    (estimated: about ten (S, A, S) arrays per run, plus its recorded curves)."""
    S, A = mdp.n_states, mdp.n_actions
    per_run = 8 * (10 * S * A * S + 3 * (steps // record_every + 2))
    need = per_run * runs * workers
    avail = _available_memory()
    if avail is None:  # pragma: no cover - not on this platform
        return
    if need > 0.8 * avail:
        raise ValueError(
            f"runs={runs} with steps={steps} needs about {need / 2**30:.1f} GiB ({per_run / 2**20:.2f} MiB "
            f"per run, {workers} task(s) at once); this machine has {avail / 2**30:.1f} GiB available"
        )


def _validate(args: argparse.Namespace):
    runs = check_int(args.runs, "runs", low=1, high=MAX_RUNS)
    steps = check_int(args.steps, "steps", low=1, high=MAX_STEPS)
    seed = check_int(args.seed, "seed", low=0)
    preset = REPLICATION_PRESET["config"] if args.preset == "replication" else {}
    record_every = check_int(
        args.record_every if args.record_every is not None else preset.get("record_every", 10), "record_every", low=1
    )
    if args.workers is not None:
        check_int(args.workers, "workers", low=1)
    exps = (
        [1, 2, 3] if str(args.experiment) == "all" else [check_int(int(args.experiment), "experiment", low=1, high=3)]
    )
    if args.instance is not None:
        mdp = load_instance(args.instance)
    else:
        mdp = make_gridworld(check_int(args.instance_seed, "instance_seed", low=0), reading=args.reading)
    if any(get_experiment(e).needs_change for e in exps):  # the change must exist before anything runs
        path_states(mdp, GAMMA, include_goal=False)
    # tasks at once on this machine: the workers, or a local dask cluster's
    _check_memory(runs, steps, record_every, mdp, args.workers or (LOCAL_DASK_WORKERS if args.dask == "local" else 1))
    return runs, steps, seed, record_every, exps, mdp


def _instance_meta(mdp, gamma):
    opt = mdp.solve(gamma)
    meta = dict(mdp.meta.items())
    meta.update(
        {
            "n_states": mdp.n_states,
            "n_actions": mdp.n_actions,
            "start": mdp.start,
            "reward_on_arrival": mdp.reward_on_arrival,
            "v_star_start": float(opt.V[mdp.start]),
            "optimal_policy": opt.policy.tolist(),
        }
    )
    path = most_likely_path(mdp, opt.policy)
    meta["optimal_path"] = path
    if "noisy" in mdp.meta and "negative" in mdp.meta and "goal" in mdp.meta:
        meta["has_property"] = bool(has_property(mdp, gamma))
        meta["row_entropy"] = row_entropy_report(mdp)
    return meta, path


def _report(meta, exps_out, claims_all, tol_sens, published=None) -> str:
    """report.md: the run's header, then per metric its claims and their tolerance sensitivity,
    then the final errors per agent (and the published replication's numbers beside ours)."""
    lines = _report_header(meta)
    for metric, title in (
        ("model_error", "paper's metric: greedy policy of the learned model"),
        ("agent_error", "the agents' own acting policies"),
    ):
        lines += _claims_lines(claims_all[metric], title)
        lines += _critical_lines(claims_all[metric], title)
        lines += _tolerance_lines(tol_sens[metric], title)
    lines += _final_error_lines(exps_out)
    if published:
        lines += _published_lines(published)
    lines += [
        "",
        "Figures: `figure1_model_error.png`, `figure1_agent_error.png` (mean ± std across runs), "
        "`final_errors.png` (each run's final error, paper's metric, with the tolerance lines at "
        "1, 2, 5 and 10 % of |V*(s_I)|), `performance_profile.png` (the share of runs whose final error is at "
        "most tau, against tau, with 95 % bootstrap bands), `environment.png`. Every parameter and seed is in `results.json`.",
        "",
    ]
    return "\n".join(lines)


def _report_header(meta: dict) -> list[str]:
    """report.md's title, the exploratory warning, the instance and the run's sizes and rule."""
    lines = ["# Reproduction of Figure 1 (Lopes et al., NIPS 2012, Section 4)", ""]
    if meta["exploratory"]:
        lines += [
            "**Exploratory run: too small to decide the claims** ("
            + "; ".join(meta["exploratory_reasons"])
            + "). The verdicts below describe this run only.",
            "",
        ]
    inst = meta["instance"]
    lines += [
        f"Instance: `{inst.get('name')}` (seed {inst.get('instance_seed', 'n/a')}, reading "
        f"{inst.get('reading', 'n/a')}); V*(s_I) = {format_number(inst['v_star_start'], decimals=3)} "
        f"with gamma = {meta['gamma']}; "
        f"property (optimal path avoids noisy and negative cells): {inst.get('has_property', 'n/a')}; "
        f"optimal path {inst['optimal_path']}.",
        "",
    ]
    if "row_entropy" in inst:
        h = inst["row_entropy"]
        exp_h = ", ".join(f"{k}: {format_number(v, decimals=2)}" for k, v in h["expected_entropy_5_outcomes"].items())
        noisy = format_number(h["measured_mean_entropy_noisy"], decimals=2)
        other = format_number(h["measured_mean_entropy_other"], decimals=2)
        lines += [
            f"Measured mean successor entropy: noisy cells {noisy} nats, "
            f"other cells {other} nats (Dirichlet expectation over 5 "
            f"outcomes: {exp_h}).",
            "",
        ]
    lines += [
        f"{meta['runs']} runs x {meta['steps']} steps, reset every {meta['reset_every']} steps, k = {meta['k']}, "
        f"metric recorded every {meta['record_every']} steps, root seed {meta['seed']}. "
        f"Wall time of the tasks {meta['task_wall_time_s']:.1f} s.",
        "",
        f"Verdict rule: {meta['claims_rule']}",
        "",
    ]
    return lines


def _claims_lines(claims: list[dict], title: str) -> list[str]:
    """report.md's table of the scored ``claims`` of one metric: a row per agent, one overall."""
    lines = [
        f"## Claims — {title}",
        "",
        "| exp | claim | agent | final error (95% CI) | converged runs | extra | evidence flags | verdict |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        for j, r in enumerate(c["per_agent"]):
            extra = ""
            if "ratio" in r:
                settle = [format_number(r[key], decimals=0) for key in ("settling_mean", "settling_mean_original")]
                ratio = [format_number(r[key], decimals=2) for key in ("ratio", "ratio_ci_low", "ratio_ci_high")]
                surv = [format_number(r[key], decimals=2) for key in _SURVIVAL_KEYS]
                extra = (
                    f"Kaplan-Meier median-time ratio {surv[0]} [{surv[1]}, {surv[2]}] vs {r['compared_with']} "
                    f"(to the level it reaches, {format_number(r['level'], decimals=2)}; restricted-mean ratio "
                    f"{format_number(r['rmst_ratio'], decimals=2)}); "
                    f"error-area ratio {ratio[0]} [{ratio[1]}, {ratio[2]}]; "
                    f"settling {settle[0]} vs {settle[1]} steps, never settled "
                    f"{r['censored_runs']}/{r['runs']} vs {r['censored_runs_original']}/{r['runs']}"
                )
            err = [format_number(r[key], decimals=2) for key in ("final_error_mean", "ci_low", "ci_high", "tol")]
            flags = "; ".join(("**" + f["text"] + "**") if f["decides"] else f["text"] for f in r.get("evidence", []))
            lines.append(
                f"| {c['experiment']} | {c['claim'] if j == 0 else ''} | {r['agent']} | "
                f"{err[0]} [{err[1]}, {err[2]}] (tol {err[3]}) | "
                f"{r['converged_runs']}/{r['runs']} | {extra} | {flags} | {r['verdict']} |"
            )
        setup = " (follows from the setup: see the bold flags)" if c.get("decided_by_setup") else ""
        lines.append(f"| {c['experiment']} | **overall: {c['id']}** | | | | | | **{c['verdict']}**{setup} |")
    lines += [
        "",
        "Evidence flags are computed from the run: pairs marked known at step 0, pairs never tried by the "
        "end, the error random actions alone put under an acting policy (the optimal policy mixed with "
        "epsilon random actions), runs in which zeta-R-MAX ends with no pair known. A flag in bold fixes "
        "the agent's verdict by itself: that verdict follows from the setup, not from what was learned.",
        "",
    ]
    return lines


_SURVIVAL_KEYS = ("survival_ratio", "survival_ratio_ci_low", "survival_ratio_ci_high")


def _critical_text(c: dict) -> str:
    """A claim's critical value with its interval, as a percentage of |V*(s_I)| or a factor."""
    crit = c["critical"]
    pct = crit["parameter"] == "converge_tol_fraction"
    vals = [crit["value"], *crit["ci"], crit["default"]]
    f = [format_number(100 * v if pct else v, decimals=2) + (" %" if pct else "") for v in vals]
    name = "tol" if pct else "factor"
    return f"{name} {f[0]} [{f[1]}, {f[2]}] (default {f[3]})"


def _exact_text(c: dict) -> str:
    """Each agent's share of runs ending on an exactly optimal greedy policy."""
    return "; ".join(
        f"{r['agent']} {r['exact_optimal_runs']}/{r['runs']} [{100 * r['exact_optimal_ci'][0]:.0f}, "
        f"{100 * r['exact_optimal_ci'][1]:.0f} %]"
        for r in c["per_agent"]
    )


def _critical_lines(claims: list[dict], title: str) -> list[str]:
    """report.md's table of each claim's critical value, whether the reading decides its verdict,
    and the constant-free reading (exactly optimal final policies)."""
    lines = [
        f"### Critical values and the exact-policy reading — {title}",
        "",
        "The critical value is the value of the claim's constant (tol as a percentage of |V*(s_I)|, or the "
        "slowdown factor) at which its verdict changes, with a 95 % bootstrap interval over runs; when the "
        "interval contains the default, the verdict *depends on the reading*. The exact-policy reading needs no "
        "constant: the runs whose last greedy policy is exactly optimal at s_I (Clopper-Pearson interval). "
        "Each claim's verdict at every value of the grid is `profile` in results.json.",
        "",
        "| claim | headline verdict | reading | critical value (95% CI) | tolerance verdict | "
        "exactly optimal final policy | policy verdict |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        mark = " (depends on the reading)" if c["depends_on_reading"] else ""
        lines.append(
            f"| {c['id']} | **{c['verdict']}**{mark} | {c['reading']} | {_critical_text(c)} | "
            f"{c['tolerance_verdict']} | {_exact_text(c)} | {c['policy_verdict']} |"
        )
    lines.append("")
    return lines


def _tolerance_lines(sens: dict, title: str) -> list[str]:
    """report.md's table of each claim's verdict at each tolerance of one metric (``sens``)."""
    labels = [f"{100 * f:g}%" for f in TOLERANCE_FRACTIONS]
    robust = robust_claims(sens)
    lines = [
        f"### Tolerance sensitivity — {title}",
        "",
        "Each claim's overall verdict with tol at each fraction of |V*(s_I)| (everything else unchanged). "
        "A claim is *robust* only when its verdict is the same at every tolerance of the range.",
        "",
        "| claim | " + " | ".join(f"tol {x}" for x in labels) + " | robust |",
        "|---|" + "---|" * len(labels) + "---|",
    ]
    for cid, v in sens.items():
        cells = " | ".join(v.get(x, "") for x in labels)
        lines.append(f"| {cid} | {cells} | {'yes' if robust[cid] else 'no'} |")
    lines.append("")
    return lines


def _final_error_lines(exps_out: dict) -> list[str]:
    """report.md's table of each agent's final errors (mean ± sd over runs) and seconds."""
    lines = [
        "## Final errors per agent",
        "",
        "| exp | agent | model error (mean ± sd) | agent-policy error (mean ± sd) | seconds |",
        "|---|---|---|---|---|",
    ]
    for e, eo in exps_out.items():
        for name, a in eo["agents"].items():
            m, g = (
                [format_number(a[key][stat], decimals=2) for stat in ("mean", "std")]
                for key in ("final_model_error", "final_agent_error")
            )
            lines.append(f"| {e} | {name} | {m[0]} ± {m[1]} | {g[0]} ± {g[1]} | {a['seconds']:.1f} |")
    return lines


def _published_lines(rows: list[dict]) -> list[str]:
    lines = [
        "",
        "## The published replication's numbers beside ours",
        "",
        "Its Figure 2 (experiment 1, correct prior; the paper's metric, sign dropped): the mean error over the "
        "last 500 steps and the error at step 900, against our mean with its 95 % bootstrap percentile interval "
        "over runs. Where a number lies outside our interval, docs/experiment-readings.md says why the two "
        "implementations differ.",
        "",
        "Sources: *reproduced* = "
        + REPLICATION_PROVENANCE["reproduced"]
        + "; *stored* = "
        + REPLICATION_PROVENANCE["stored"]
        + " (where it differs, its number is shown too). "
        "Where the published standard error is known, the last column is Welch's two-sample interval of "
        "ours minus the published.",
        "",
        "| agent | measure | published (source) | ours (95% CI) | inside our interval | ours - published (Welch 95%) |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        ours = [format_number(r[k], decimals=2) for k in ("mean", "ci_low", "ci_high")]
        src = r.get("source", "stored")
        if "stored_file_value" in r:
            src += f"; stored figure {r['stored_file_value']:g}"
        diff = "published standard error not known"
        if "difference_ci" in r:
            d = [format_number(v, decimals=2) for v in r["difference_ci"]]
            diff = f"[{d[0]}, {d[1]}]" + (" (consistent)" if r["consistent"] else "")
        lines.append(
            f"| {r['agent']} | {r['measure']} | {r['published']:g} ({src}) | {ours[0]} [{ours[1]}, {ours[2]}] | "
            f"{'yes' if r['inside'] else 'no'} | {diff} |"
        )
    return lines


def _wrong_prior(args: argparse.Namespace, preset: dict) -> str:
    """``--wrong-prior``, or the former ``--prior-support`` (all = every), or the preset's, or "every"."""
    old = {"all": "every", "support": "support"}.get(args.prior_support) if args.prior_support else None
    if old and args.wrong_prior and old != args.wrong_prior:
        raise ValueError(
            f"--prior-support {args.prior_support} contradicts --wrong-prior {args.wrong_prior}; give one of them"
        )
    return args.wrong_prior or old or preset.get("wrong_prior", "every")


def _claim_flags(claim: dict, agent_claims: list) -> list[dict]:
    """The evidence flags of a claim under both metrics (the acting-policy flags only once)."""
    out = list(claim.get("evidence", []))
    seen = {(f["flag"], f["text"]) for f in out}
    for c in agent_claims:
        if c["id"] == claim["id"]:
            out += [f for f in c.get("evidence", []) if (f["flag"], f["text"]) not in seen]
    return out


def run(args: argparse.Namespace) -> int:
    """Run ``zeta-verify experiments`` holding the lock on ``--out`` it takes (two runs cannot interleave)."""

    return holding_out_locks(_run)(args)


def _run(args: argparse.Namespace) -> int:
    """Run the experiments and write the outputs; return 0.

    ``results.json``::

        {"meta": {"versions", "seed", "command", "started_utc", "executor": {"workers", "dask"},
                  "runs", "steps", "reset_every", "k", "gamma",
                  "record_every", "change", "task_wall_time_s", "n_tasks_run",
                  "n_tasks_resumed", "task_cpu_seconds",
                  "instance": {...},
                  "wrong_prior", "preset": "replication" | null,
                  "agent_params": AGENT_PARAMS with the preset's, "claims_rule": str,
                  "exploratory": bool, "exploratory_reasons": [str, ...]},
         "published_replication": [{"agent", "measure", "published", "mean", "ci_low", "ci_high",
                                    "inside"}, ...]   (only with --preset replication),
         "tolerance_sensitivity": {"<claim id>": {"1%": verdict, "2%": ..., "5%": ..., "10%": ...}},
             (the paper's metric; "tolerance_sensitivity_by_metric" has both metrics and
             "tolerance_robust" {metric: {"<claim id>": bool}} whether a verdict is the same at all),
         "experiments": {"<e>": {"config": {...}, "changed_states": [[...] per run] | null,
                                 "agents": {"<agent>": {"params": {...}, "seconds", "n_plans",
                                     "steps": [...],
                                     "model_error": {"mean": [...], "std": [...], "stderr": [...]},
                                     "agent_error": {...},
                                     "final_model_error": {"mean", "std", "per_run": [...]},
                                     "final_agent_error": {...}}},
                                 "claims": {"model_error": [...], "agent_error": [...]}}}}

    Each claim has ``evidence`` (flags of :func:`verify.claims.experiments.evidence_flags`, also per
    agent) and ``decided_by_setup`` (a flag fixes an agent's verdict).

    The steps: :func:`parse_plan` (arguments -> :class:`ExperimentPlan`), :func:`plan_tasks`,
    :func:`run_planned_tasks` (the task store), :func:`decide`, :func:`summarise`,
    :func:`build_meta`, :func:`write_results`, :func:`draw_figures`, report.md and
    :func:`print_summary`.
    """
    t_start = time.time()
    figure_options = check_plot_options(
        getattr(args, "plot_format", "png"), getattr(args, "dpi", FIGURE_DPI), names=("--format", "--dpi")
    )
    plan = parse_plan(args)
    inst_meta, path = _instance_meta(plan.mdp, plan.first.gamma)
    tasks, settings = plan_tasks(plan)
    done = run_planned_tasks(plan, tasks, settings)
    verdicts = decide(plan, done.results)
    tables = summarise(plan, done.results, verdicts.claims)
    meta = build_meta(plan, done, inst_meta, started=t_start, n_tasks=len(tasks))
    write_results(done.out, meta, verdicts, tables)
    everything = bool(getattr(args, "all_plots", True))
    left = draw_figures(plan, tables, done.results, path, done.out, *figure_options, secondary=everything)
    report = _report(meta, tables.experiments, verdicts.claims, verdicts.tolerance, verdicts.published)
    if left:
        report += f"\nNot drawn by this run: {', '.join(f'`{f}`' for f in left)}; {_more_figures(plan, left)}.\n"
    atomic_write_text(done.out / "report.md", report)
    print_summary(verdicts, n_tasks=len(tasks), n_resumed=done.n_resumed, wall=done.wall, out=done.out)
    if left:
        print(f"{len(left)} more figures ({', '.join(left)}): {_more_figures(plan, left)}")
    return 0


def _more_figures(plan: ExperimentPlan, left: list[str]) -> str:
    """How to draw the figures ``left`` of a run of ``plan``: the same command with ``--resume
    --all-plots`` (its saved tasks are reused: no agent runs again)."""
    extra = [o for o in ("--resume", "--all-plots") if o not in plan.command.split()]
    return f"{' '.join([plan.command, *extra])} draws them from the saved tasks"


@dataclass(frozen=True)
class ExperimentPlan:
    """A validated ``zeta-verify experiments`` run (the output of :func:`parse_plan`): sizes and
    seed, the experiments in order with their configurations (``cfgs[e]``), the instance, the
    readings, where and how the tasks run, and the command line."""

    runs: int
    steps: int
    seed: int
    record_every: int
    exps: list[int]
    mdp: Any
    cfgs: dict[int, ExperimentConfig]
    wrong_prior: str
    params: dict | None
    preset: str | None
    change: str
    workers: int | None
    dask: str | None
    out: str
    resume: bool
    command: str

    @property
    def first(self) -> ExperimentConfig:
        """The first experiment's configuration (the settings every experiment shares)."""
        return self.cfgs[self.exps[0]]


def parse_plan(args: argparse.Namespace) -> ExperimentPlan:
    """The command line's arguments checked and turned into an :class:`ExperimentPlan`; bad input
    raises ValueError/TypeError naming the option (nothing is written). Each experiment's
    configuration is its :class:`~verify.claims.experiment_specs.ExperimentSpec` settings with
    the options, the preset's settings where an option is not given."""
    runs, steps, seed, record_every, exps, mdp = _validate(args)
    replan: dict[str, Any] = (
        {} if args.replan_every is None else {"replan_every": check_int(args.replan_every, "replan_every", low=1)}
    )
    preset = REPLICATION_PRESET if args.preset == "replication" else {"config": {}, "agent_params": {}}
    wrong_prior = _wrong_prior(args, preset["config"])
    extra = {k: v for k, v in preset["config"].items() if k in ("final_window_fraction", "change_states")}
    for key in ("ties", "beb_model"):  # the option given, else the preset's, else the default
        given = getattr(args, key, None)
        if given is not None or key in preset["config"]:
            extra[key] = given if given is not None else preset["config"][key]
    cfgs = {
        e: ExperimentConfig(
            **get_experiment(e).settings,
            n_runs=runs,
            n_steps=steps,
            record_every=record_every,
            change=args.change,
            change_at=round(0.3 * steps),
            planner=args.planner,
            engine=args.engine,
            wrong_prior=wrong_prior,
            **replan,
            **extra,
        )
        for e in exps
    }
    _check_change_sets(cfgs, mdp)
    return ExperimentPlan(
        runs=runs,
        steps=steps,
        seed=seed,
        record_every=record_every,
        exps=exps,
        mdp=mdp,
        cfgs=cfgs,
        wrong_prior=wrong_prior,
        params=preset["agent_params"] or None,
        preset=args.preset,
        change=args.change,
        workers=args.workers,
        dask=args.dask,
        out=args.out,
        resume=bool(args.resume),
        command=" ".join(["zeta-verify", *getattr(args, "argv", ["experiments"])]),
    )


def _check_change_sets(cfgs: dict[int, ExperimentConfig], mdp) -> None:
    """An explicit change set (the replication preset's) must name states of the instance: checked
    here, before anything runs, not when experiment 3's tasks start."""
    for e, cfg in cfgs.items():
        if not get_experiment(e).needs_change or cfg.change_states is None:
            continue
        bad = [x for x in cfg.change_states if x >= mdp.n_states]
        if bad:
            raise ValueError(
                f"change_states={list(cfg.change_states)} (--preset replication's change set of experiment {e}) "
                f"must lie in 0..{mdp.n_states - 1}: the instance has {mdp.n_states} states "
                f"(states {bad} do not exist); run without --preset or on an instance with those states"
            )


#: the agents' tasks, longest first (for load balance over workers)
TASK_ORDER = ("zeta-EB", "BEB", "zeta-R-MAX", "R-MAX", "epsilon-greedy")


def plan_tasks(plan: ExperimentPlan) -> tuple[list[tuple[tuple[int, str], tuple]], dict[tuple[int, str], dict]]:
    """The (experiment, agent) tasks of ``plan`` as ``(key, args of _task)``, agent by agent in
    :data:`TASK_ORDER` and experiment by experiment, and the settings each result depends on
    (what the task store checks a resumed result against)."""
    keys = [(e, a) for a in TASK_ORDER for e in plan.exps]
    settings = {(e, a): _task_settings(plan.cfgs[e], plan.mdp, a, plan.seed, plan.params) for e, a in keys}
    tasks = [((e, a), (asdict(plan.cfgs[e]), plan.mdp, a, plan.seed, plan.params)) for e, a in keys]
    return tasks, settings


@dataclass(frozen=True)
class TaskOutcome:
    """What :func:`run_planned_tasks` gives: ``results[e][agent]`` (outputs of ``run_one``, agents
    in ``AGENT_NAMES`` order), the number of tasks resumed, their wall time and the output folder."""

    results: dict[int, dict[str, dict]]
    n_resumed: int
    wall: float
    out: Path


def run_planned_tasks(plan: ExperimentPlan, tasks: list, settings: dict) -> TaskOutcome:
    """Run ``tasks`` through the task store on the plan's executor, reusing with ``--resume`` the
    saved results whose settings match. The output folder is created (and locked) once the
    executor, the scheduler address included, is up: bad input writes nothing. Ctrl-C or SIGTERM
    cancels the tasks not yet started; each finished task is already saved."""
    with sigterm_as_interrupt(), executor(plan.workers, plan.dask) as ex:
        out = ensure_out_dir(plan.out, "out", lock=True)  # held until run returns
        store = TaskStore(out / "tasks", "experiment")
        t0 = time.perf_counter()
        done, n_resumed = run_stored(
            _task, tasks, store, settings, ex, resume=plan.resume, decode=_decode_task, desc="experiment tasks"
        )
    wall = time.perf_counter() - t0
    results = {e: {a: done[(e, a)] for a in AGENT_NAMES} for e in plan.exps}
    return TaskOutcome(results, n_resumed, wall, out)


@dataclass(frozen=True)
class Verdicts:
    """What :func:`decide` gives, per metric of :data:`METRICS`: the scored claims
    (``claims[metric]``) and their verdicts at each tolerance (``tolerance[metric]``); why the run
    is too small to decide them (``exploratory``, empty when it is not), and the published
    replication's numbers beside ours (``published``, with ``--preset replication`` only)."""

    claims: dict[str, list[dict]]
    tolerance: dict[str, dict]
    exploratory: list[str]
    published: list[dict] | None


def decide(plan: ExperimentPlan, results: dict) -> Verdicts:
    """Score the registry's experiment-level claims on ``results`` under both metrics, at the
    configured tolerance and at each of ``TOLERANCE_FRACTIONS``; compare with the published
    replication on the experiment whose spec says so, with ``--preset replication``."""
    claims_all = {m: evaluate_claims(results, plan.cfgs, metric=m, seed=plan.seed) for m in METRICS}
    tol_sens = {m: tolerance_sensitivity(results, plan.cfgs, metric=m, seed=plan.seed) for m in METRICS}
    published = None
    if plan.preset == "replication":
        e = next((e for e in plan.exps if get_experiment(e).compares_published), None)
        if e is not None:
            published = compare_published(results[e], plan.cfgs[e], seed=plan.seed)
    return Verdicts(claims_all, tol_sens, exploratory_reasons(plan.runs, plan.steps), published)


@dataclass(frozen=True)
class Tables:
    """What :func:`summarise` gives: ``experiments[e]`` (results.json's ``experiments`` entries)
    and the rows of curves.csv, final_errors.csv and claims.csv."""

    experiments: dict[int, dict[str, Any]]
    curve_rows: list[dict]
    final_rows: list[dict]
    claim_rows: list[dict]


def summarise(plan: ExperimentPlan, results: dict, claims_all: dict[str, list[dict]]) -> Tables:
    """results.json's per-experiment entries (settings, changed states, each agent's curves and
    final errors, the claims) and the rows of the CSV files, from the tasks' ``results`` and the
    scored claims of :func:`decide`."""
    exps_out: dict[int, dict[str, Any]] = {}
    curve_rows: list[dict] = []
    final_rows: list[dict] = []
    for e in plan.exps:
        cfg = plan.cfgs[e]
        agents = {}
        changed = None
        for name, res in results[e].items():
            changed = res["changed_states"] if res["changed_states"] is not None else changed
            entry = agents[name] = _agent_entry(res, cfg)
            curve_rows += _curve_rows(e, name, entry, plan.runs)
            final_rows += _final_rows(e, name, entry, res, plan.runs)
        exps_out[e] = {
            "config": _config_dict(cfg),
            "changed_states": changed,
            "agents": agents,
            "claims": {m: [c for c in claims_all[m] if c["experiment"] == e] for m in METRICS},
        }
    return Tables(exps_out, curve_rows, final_rows, _claim_rows(claims_all))


def _agent_entry(res: dict, cfg: ExperimentConfig) -> dict:
    """One agent's entry of results.json: its parameters and timings, its curves (mean, std and
    stderr per record) and its final errors (mean over the final window, per run) per metric."""
    entry = {
        "params": res["params"],
        "seconds": res["seconds"],
        "cpu_seconds": res["cpu_seconds"],
        "n_plans": res["n_plans"],
        "steps": res["steps"],
    }
    w = res["steps"] >= (1 - cfg.final_window_fraction) * cfg.n_steps
    for metric in METRICS:
        entry[metric] = summarize(res[metric])
        fin = res[metric][:, w].mean(axis=1)
        entry["final_" + metric] = {
            "mean": float(fin.mean()),
            "std": float(fin.std(ddof=1)) if fin.size > 1 else 0.0,
            "per_run": fin,
        }
    return entry


def _curve_rows(e: int, name: str, entry: dict, runs: int) -> list[dict]:
    """curves.csv's rows of one agent of experiment ``e``: one per metric and record."""
    rows = []
    for metric in METRICS:
        s = entry[metric]
        for j, st in enumerate(entry["steps"]):
            rows.append(
                {
                    "experiment": e,
                    "agent": name,
                    "metric": metric,
                    "step": int(st),
                    "mean": s["mean"][j],
                    "std": s["std"][j],
                    "stderr": s["stderr"][j],
                    "runs": runs,
                }
            )
    return rows


def _final_rows(e: int, name: str, entry: dict, res: dict, runs: int) -> list[dict]:
    """final_errors.csv's rows of one agent of experiment ``e``: one per run."""
    return [
        {
            "experiment": e,
            "agent": name,
            "run": i,
            "final_model_error": entry["final_model_error"]["per_run"][i],
            "final_agent_error": entry["final_agent_error"]["per_run"][i],
            "v_star_final": res["v_star"][i, -1],
        }
        for i in range(runs)
    ]


def _claim_rows(claims_all: dict[str, list[dict]]) -> list[dict]:
    """claims.csv's rows: one per metric, claim and agent."""
    return [
        {
            "metric": m,
            "experiment": c["experiment"],
            "id": c["id"],
            "claim": c["claim"],
            "overall_verdict": c["verdict"],
            **r,
        }
        for m in METRICS
        for c in claims_all[m]
        for r in c["per_agent"]
    ]


def _claim_row(claim: Claim, change_at: int) -> list:
    """results.json's row of an experiment-level ``claim``: [experiment, id, text, agents, kind]
    from its ``experiment`` and ``meta`` (``{change_at}`` in the text filled in)."""
    m = claim.meta
    text = m["text"].format(change_at=change_at) if "text" in m else claim.statement
    return [claim.experiment, m.get("id", claim.name), text, tuple(m.get("agents", ())), m.get("kind", claim.kind)]


def build_meta(plan: ExperimentPlan, done: TaskOutcome, inst_meta: dict, *, started: float, n_tasks: int) -> dict:
    """results.json's ``meta``: versions, command and executor, the run's settings, the tasks'
    counts and times, the instance, the agents' parameters, the claims and their rule."""
    first, results = plan.first, done.results
    exploratory = exploratory_reasons(plan.runs, plan.steps)
    return {
        **run_meta(seed=plan.seed, started=started, command=plan.command, workers=plan.workers, dask=plan.dask),
        "runs": plan.runs,
        "steps": plan.steps,
        "reset_every": first.reset_every,
        "k": first.k,
        "gamma": first.gamma,
        "record_every": plan.record_every,
        "change": plan.change,
        "change_at": first.change_at,
        "wrong_prior": plan.wrong_prior,
        "preset": plan.preset,
        "task_wall_time_s": done.wall,
        "n_tasks_run": n_tasks - done.n_resumed,
        "n_tasks_resumed": done.n_resumed,
        "task_cpu_seconds": float(sum(results[e][a]["cpu_seconds"] for e in plan.exps for a in AGENT_NAMES)),
        "instance": inst_meta,
        "agent_params": {a: {**AGENT_PARAMS[a], **(plan.params or {}).get(a, {})} for a in AGENT_NAMES},
        "claims": [_claim_row(c, first.change_at) for c in all_claims() if c.level == "experiment"],
        "seed_scheme": "run i of experiment e: SeedSequence(seed, spawn_key=(e, i)).spawn(4) = "
        "(environment noise, agent noise, experiment-2 random prior, experiment-3 change); "
        "the same run seeds for every agent",
        "claims_rule": claims_rule(first),
        "exploratory": bool(exploratory),
        "exploratory_reasons": exploratory,
        "wall_time_s": time.time() - started,
    }


def write_results(out: Path, meta: dict, verdicts: Verdicts, tables: Tables) -> None:
    """Write results.json (strict JSON, atomically), curves.csv, final_errors.csv and claims.csv."""
    tol_sens = verdicts.tolerance
    doc: dict[str, Any] = {
        "meta": meta,
        "tolerance_sensitivity": tol_sens["model_error"],
        "tolerance_sensitivity_by_metric": tol_sens,
        "tolerance_robust": {m: robust_claims(v) for m, v in tol_sens.items()},
        "experiments": {str(e): v for e, v in tables.experiments.items()},
    }
    if verdicts.published is not None:
        doc["published_replication"] = verdicts.published
    atomic_write_json(out / "results.json", doc)
    write_csv(out / "curves.csv", tables.curve_rows)
    write_csv(out / "final_errors.csv", tables.final_rows)
    write_csv(out / "claims.csv", tables.claim_rows)


def draw_figures(
    plan: ExperimentPlan,
    tables: Tables,
    results: dict,
    path: list,
    out: Path,
    plot_format: str = "png",
    dpi: int = FIGURE_DPI,
    *,
    secondary: bool = True,
) -> list[str]:
    """Draw the :data:`~verify.claims.experiment_specs.FIGURES` (each with a panel per experiment
    whose spec lists it) and, on the 5 x 5 grid world, ``environment.<format>`` with the optimal
    ``path``, every one as ``plot_format`` at ``dpi``; with ``secondary=False`` only the paper's
    Figure 1 (the panels of :data:`PAPER_METRIC`). The curves' bands are bootstrap intervals over the
    runs (the per-run curves of ``results``), clipped to [0, |V*(s_I)|]. Returns the names of the
    figures left out (empty with ``secondary``)."""

    agents_out = {e: tables.experiments[e]["agents"] for e in plan.exps}
    v_star = {e: abs(float(np.mean(results[e][AGENT_NAMES[0]]["v_star"][:, -1]))) for e in plan.exps}
    left = []
    for fig in FIGURES:
        exps = [e for e in plan.exps if fig.name in get_experiment(e).figures]
        if not exps:
            continue
        if not (secondary or (fig.kind == "panels" and fig.metric == PAPER_METRIC)):
            left.append(fig.name)
            continue
        file = out / f"{fig.name}.{plot_format}"
        if fig.kind == "panels":
            curves = {
                e: {
                    n: {"steps": a["steps"], **{m: {**a[m], "per_run": results[e][n][m]} for m in METRICS}}
                    for n, a in agents_out[e].items()
                }
                for e in exps
            }
            top = max(v_star[e] for e in exps)
            data_max = max(float(np.max(results[e][n][fig.metric])) for e in exps for n in agents_out[e])
            plot_panels(
                curves,
                file,
                metric=fig.metric,
                ylabel=fig.ylabel,
                change_at=plan.first.change_at,
                dpi=dpi,
                value_range=(0.0, top if data_max <= top else None),  # [0, |V*|]: the error's range
            )
        elif fig.kind == "performance_profile":
            _draw_profiles(plan, agents_out, results, exps, file, fig.metric, dpi=dpi)
        else:
            plot_final_errors(
                {e: {n: a[f"final_{fig.metric}"]["per_run"] for n, a in agents_out[e].items()} for e in exps},
                v_star,
                file,
                fractions=TOLERANCE_FRACTIONS,
                ylabel=fig.ylabel,
                dpi=dpi,
            )
    if plan.mdp.n_states == 25 and not secondary:
        left.append("environment")
    elif plan.mdp.n_states == 25:
        plot_environment(plan.mdp, path, out / f"environment.{plot_format}", dpi=dpi)
    return left


#: Evidence flags that are shares of pairs (``never_tried``, ``known_at_step_0``) below this share are
#: listed in report.md only, not on the terminal (a pair or two of a grid's, in a few runs, is noise),
#: unless the flag decides a verdict.
TERMINAL_FLAG_FLOOR = 0.01
_SHARE_FLAGS = ("never_tried", "known_at_step_0")


def terminal_flags(flags: list[dict]) -> list[dict]:
    """The evidence flags worth the terminal: those that decide a verdict, and those at or above
    :data:`TERMINAL_FLAG_FLOOR` (the flags that are shares of pairs; the others always)."""
    return [
        f for f in flags if f["decides"] or f["flag"] not in _SHARE_FLAGS or float(f["value"]) >= TERMINAL_FLAG_FLOOR
    ]


def overall_line(verdicts: Verdicts) -> str:
    """One line: how many claims each verdict has under the paper's metric, how many are robust to the
    tolerance, and whether the run is exploratory."""
    claims = verdicts.claims["model_error"]
    counts: dict[str, int] = {}
    for c in claims:
        counts[c["verdict"]] = counts.get(c["verdict"], 0) + 1
    robust = robust_claims(verdicts.tolerance["model_error"])
    parts = ", ".join(f"{n} {v}" for v, n in counts.items())
    n_robust = sum(bool(robust.get(c["id"])) for c in claims)
    tail = "; EXPLORATORY (too small to decide)" if verdicts.exploratory else ""
    return f"overall: {len(claims)} claims, {parts} (paper metric); {n_robust} robust to the tolerance{tail}"


def _draw_profiles(
    plan: ExperimentPlan, agents_out: dict, results: dict, exps: list, file: Path, metric: str, dpi: int = FIGURE_DPI
) -> None:
    """performance_profile.<format>: each experiment's share of runs with final error at most tau, at ``dpi``."""
    from verify.figures.experiments import plot_performance_profiles  # lazy: matplotlib is heavy

    exact = {}
    for e in exps:
        scale = {n: np.maximum(1.0, np.abs(np.asarray(r["v_star"])[:, -1])) for n, r in results[e].items()}
        exact[e] = {
            n: (int((np.asarray(r[metric])[:, -1] <= EXACT_TOL * scale[n]).sum()), int(np.asarray(r[metric]).shape[0]))
            for n, r in results[e].items()
        }
    plot_performance_profiles(
        {e: {n: a[f"final_{metric}"]["per_run"] for n, a in agents_out[e].items()} for e in exps},
        {e: float(np.mean(results[e][AGENT_NAMES[0]]["v_star"][:, -1])) for e in exps},
        file,
        exact=exact,
        default=plan.first.converge_tol_fraction,
        dpi=dpi,
    )


def print_summary(verdicts: Verdicts, *, n_tasks: int, n_resumed: int, wall: float, out: Path) -> None:
    """The terminal's summary: the exploratory warning, one line per claim (verdicts under both
    metrics, robustness, text) with its evidence flags at or above :data:`TERMINAL_FLAG_FLOOR`
    (all of them are in report.md), the published comparison, the overall line, the tasks."""
    claims_all = verdicts.claims
    if verdicts.exploratory:
        print("EXPLORATORY run, too small to decide the claims: " + "; ".join(verdicts.exploratory))
    robust = robust_claims(verdicts.tolerance["model_error"])
    print(f"{'claim':6s} {'paper metric':15s} {'agent policy':15s} {'robust':7s} text")
    agent_verdicts = {(c["experiment"], c["id"]): c["verdict"] for c in claims_all["agent_error"]}
    for c in claims_all["model_error"]:
        rb = "yes" if robust.get(c["id"]) else "no"
        av = agent_verdicts.get((c["experiment"], c["id"]), "")
        print(f"{c['id']:6s} {c['verdict']:15s} {av:15s} {rb:7s} {c['claim']}")
        mark = ", depends on the reading" if c["depends_on_reading"] else ""
        print(f"{'':6s} - critical {_critical_text(c)}{mark}; exactly optimal: {_exact_text(c)}")
        for f in terminal_flags(_claim_flags(c, claims_all["agent_error"])):
            print(
                f"{'':6s} {'! ' if f['decides'] else '- '}{f['text']}{' (decides the verdict)' if f['decides'] else ''}"
            )
    if verdicts.published:
        inside = sum(r["inside"] for r in verdicts.published)
        print(f"published replication numbers inside our 95 % interval: {inside}/{len(verdicts.published)} (report.md)")
        known = [r for r in verdicts.published if "consistent" in r]
        if known:
            ok = sum(r["consistent"] for r in known)
            print(f"  consistent with the published mean and its standard error (Welch 95 %): {ok}/{len(known)}")
    print(overall_line(verdicts))
    print(f"{n_tasks} tasks run, {n_resumed} resumed, {wall:.1f} s; report: {out / 'report.md'}")
