"""Writes the notebook sources (cells without outputs); run_notebooks.py then executes them.

Kept so the notebooks can be regenerated from one reviewed file:
    python notebooks/build_notebooks.py && python notebooks/run_notebooks.py
"""

from pathlib import Path

import nbformat as nbf
from nbformat.v4 import new_code_cell as code
from nbformat.v4 import new_markdown_cell as md
from nbformat.v4 import new_notebook

HERE = Path(__file__).resolve().parent
META = {
    "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
    "language_info": {"name": "python"},
}


def save(cells, path):
    for i, cell in enumerate(cells):  # stable ids: rebuilding gives no spurious diff
        cell.id = f"cell-{i:02d}"
    nb = new_notebook(cells=cells, metadata=META)
    nbf.write(nb, path)


save(
    [
        md("""# 01 — Convergence rates: Lemma 1 and its constant

**The question.** Lemma 1 of Lopes et al. (NIPS 2012) says that for a Dirichlet learner in a stationary
environment the mean learning progress $\\langle\\hat\\zeta\\rangle = \\langle CV(D^{-k}) - CV(D)\\rangle$ vanishes
like $1/n^2$ in the number $n$ of observations. zeta-R-MAX and zeta-EB rest on it: a state-action whose
progress has vanished is treated as known. Does the rate hold, from which $n$ on, and with which constant?

The toolkit also checks a sharper, derived prediction (docs/choices.md §2): with support size $S_+$ and
pseudo-counts $a_j$,

$$n^2\\langle\\hat\\zeta\\rangle \\to k\\,C_1,\\qquad C_1 = \\frac{S_+ - 1}{2} + \\sum_{j:\\,p_j = 0} a_j ,$$

so the constant grows with $k$, does not depend on the prior when every successor has positive
probability, and does when some have none.

**How.** Every number below comes from `verify.claims.lemmas.check_lemma1` (exact binomial-marginal
means, any $n$: no Monte-Carlo noise), called through `verify.reporting.figures`; the notebook only picks
the parameters. The fitted exponent is a least-squares slope of $\\log|\\langle\\hat\\zeta\\rangle|$ on $\\log n$
over the asymptotic range, and the verdict follows the rules of the report. `ZETA_NOTEBOOK_BUDGET=smoke`
(used by the test suite) runs a smaller grid."""),
        code("""from IPython.display import Image, display

from verify.reporting.figures import (format_table, lemma1_constant_table, lemma1_overlays, lemma1_summary,
                                      notebook_budget, plot_lemma1_constant, to_png)

budget = notebook_budget()
P = {"uniform3": (1 / 3, 1 / 3, 1 / 3), "skewed3": (0.7, 0.2, 0.1), "sparse4": (0.6, 0.4, 0.0, 0.0)}
if budget == "smoke":
    distributions = {k: P[k] for k in ("skewed3", "sparse4")}
    priors, n, ks = (0.5, 2.0), [10 * 2 ** i for i in range(6)], (1, 3)
else:
    distributions = P
    priors, n, ks = (0.5, 1.0, 2.0), [10 * 2 ** i for i in range(10)], (1, 2, 4)
print(f"budget {budget}: k = 2, n = {n[0]}..{n[-1]} ({len(n)} points), priors {priors}")"""),
        md("""## 1. The checks: exponent, constant, verdict

One row per (distribution, prior): the verdict of Lemma 1's rate, the fitted exponent, $n^2\\langle\\hat\\zeta\\rangle$
at the largest $n$, its extrapolated limit, the predicted $kC_1$, whether the limit is consistent with it, and
the first $n$ from which $\\langle\\hat\\zeta\\rangle$ stays within 10% of the first-order prediction
$C_1(1/(n-k) - 1/n)$ (`pre_asymptotic_ends_at_n`)."""),
        code("""rows = lemma1_constant_table(distributions, priors, k=2, n=n)
print(format_table(rows, ["p", "prior", "verdict", "exponent", "n2_mean_at_max_n", "limit", "kC1",
                          "limit_matches_kC1", "pre_asymptotic_ends_at_n"]))"""),
        md("""## 2. The convergence curves, several priors in one figure

`lemma1_overlays` draws what `zeta-verify lemmas --overlay prior` (or `zeta-verify plot RUN_DIR --overlay prior`)
writes: for each distribution, every prior's $|\\langle\\hat\\zeta\\rangle|$ against $n$ with its fitted exponent
and verdict, and the predicted $kC_1/n^2$ as a wide pale line (one shared line when the priors share the
constant). On `skewed3` all successors have positive probability, so every prior tends to the same line;
on `sparse4` two of four successors never occur and the pseudo-counts on them enter $C_1$."""),
        code("""for png in lemma1_overlays([r for r in rows if r["p"] in ("skewed3", "sparse4")], "prior"):
    display(Image(png))"""),
        md("""## 3. The constant: $n^2\\langle\\hat\\zeta\\rangle / kC_1 \\to 1$

Dividing by the predicted constant puts every case on one scale: a curve that reaches the grey band
has its constant; how late it gets there is the pre-asymptotic regime, which is longer for larger priors
(the prior's pull towards uniform decays like $a/n$)."""),
        code("""display(Image(to_png(plot_lemma1_constant(rows))))"""),
        md("""## 4. The constant is proportional to $k$

The same check on `sparse4` with prior 1 and several $k$ (the number of most recent observations left
out by $\\hat\\zeta$): the curves are parallel, shifted by $\\log k$, each on its own $kC_1/n^2$."""),
        code("""rows_k = [row for k in ks for row in lemma1_constant_table({"sparse4": P["sparse4"]}, (1.0,), k=k, n=n)]
for row, k in zip(rows_k, ks):
    print(f"k = {k}: exponent {row['exponent']:.3f}, n^2 <zeta_hat> at n = {n[-1]}: {row['n2_mean_at_max_n']:.4f}, "
          f"predicted kC1 = {row['kC1']:g} ({row['verdict']})")
for png in lemma1_overlays(rows_k, "k"):
    display(Image(png))"""),
        md("""## What to conclude

The numbers the checks found (printed by the cell below, from the rows above):"""),
        code("""print(lemma1_summary(rows))"""),
        md("""* **The rate holds**: the verdicts and the range of the fitted exponents (close to $-2$) are in the first
  lines above, for every distribution and prior of the grid.
* **The constant is the predicted one**: $n^2\\langle\\hat\\zeta\\rangle$ approaches $kC_1$, including the part
  $a(S - S_+)$ contributed by the pseudo-counts on zero-probability successors (`sparse4`:
  $kC_1 = 2(1/2 + 2a)$), and it scales with $k$.
* **The prior sets how long the pre-asymptotic regime lasts**: compare the last lines above, prior by
  prior (at the default budget the largest prior reaches the first-order prediction last on every
  distribution). Before that point $n^2\\langle\\hat\\zeta\\rangle$ is below $kC_1$ for the larger priors
  (figure 3): a threshold on $\\hat\\zeta$ calibrated with the asymptotic constant is then conservative for
  them, while with the smallest prior it overshoots before settling.

To draw the same figures for your own cases from the command line, put one `[[case]]` per prior in a
TOML file and run `zeta-verify lemmas --cases sweep.toml --claim lemma1 --overlay prior` (or
`zeta-verify plot RUN_DIR --overlay k` on a finished run); docs/figures-and-progress.md explains the
options."""),
    ],
    str(HERE / "01_convergence_rates.ipynb"),
)

save(
    [
        md("""# 02 — The variance bound and calibration: eqs. 11-12 and Lemma 3

**The question.** To decide that a state-action is *known*, zeta-R-MAX compares the estimated progress
plus a margin with a threshold: $|\\hat\\zeta| + \\alpha\\sqrt{\\nu} < \\epsilon$. The margin rests on two variance
bounds and a Gaussian argument. Do they hold, and is the test calibrated: is a state-action whose true
progress is still $\\geq \\epsilon$ declared known with probability at most $\\delta$?

* eq. 11: $\\mathrm{Var}_D\\,CV(D) \\le \\nu$ and eq. 12: $\\mathrm{Var}_D\\,\\hat\\zeta \\le 2\\nu$, read with
  $\\langle\\nu\\rangle$ on the right (`verify.claims.lemmas.check_eq11`, `check_eq12`);
  the share of datasets whose own $\\nu(D)$ is below the variance is reported too.
* Lemma 3: with $\\alpha = \\Phi^{-1}(1-\\delta)$, the false-known rate
  $P(|\\hat\\zeta| + \\alpha\\sqrt{\\nu} < \\epsilon \\text{ and } |\\langle\\hat\\zeta\\rangle| \\ge \\epsilon)$ should not exceed
  $\\delta$; its worst case over $\\epsilon$ is at $\\epsilon^* = |\\langle\\hat\\zeta\\rangle|$ (`check_lemma3`).

**How.** All values are exact (enumeration of the head and tail count vectors), through
`verify.reporting.figures.variance_calibration`; the counterexample search is `verify.search.search_claim`
(hypothesis over $(p, n, k, a)$ with the exact oracle, shrunk to a minimal case). Three cases: a skewed
distribution with a flat prior, and two nearly degenerate ones with a small prior $a = 0.1$."""),
        code("""from IPython.display import Image, display

from verify.cases import Case
from verify.reporting.figures import (case_pngs, check_budget, format_table, notebook_budget,
                                      plot_variance_calibration, to_png, variance_calibration, variance_summary)
from verify.search import search_claim

budget = notebook_budget()
small = budget == "smoke"
cases = [
    Case("skewed3-a1", p=(0.7, 0.2, 0.1), prior=1.0, k=2, n=(4, 8, 16, 32) if small else (4, 8, 16, 32, 64)),
    Case("binary-a0.1", p=(0.9, 0.1), prior=0.1, k=1, n=(4, 8, 16, 32, 64, 128)),
    Case("deg3-a0.1", p=(0.9, 0.05, 0.05), prior=0.1, k=2, n=(8, 16, 32) if small else (8, 16, 32, 64)),
]
rows = variance_calibration(cases, budget=check_budget(budget))
print(format_table(rows, ["case", "prior", "n", "eq11", "eq12", "lemma3", "max_share_var_gt_2nu"]))"""),
        md("""## 1. The bounds and the false-known rate against $n$

Left: each variance divided by its bound (below 1: the bound holds). Right: Lemma 3's worst-case
false-known rate at the smallest $\\delta$ of each case (above the dashed line: the test declares
state-actions known too often)."""),
        code("""display(Image(to_png(plot_variance_calibration(rows))))"""),
        md("""## 2. Calibration in detail: the report's Lemma 3 figure

The figure `zeta-verify lemmas` writes for a case (`plots/<case>-calibration.png`): left, the false-known
rate against $\\delta$ for the paper's margin $\\alpha\\sqrt\\nu$ and the margin from eq. 12, at the smallest, a
middle and the largest $n$ (on the dotted diagonal the test is exactly calibrated; above it, it fails);
right, how often the margin covers $\\langle\\hat\\zeta\\rangle$ against its nominal level $\\Phi(\\alpha)$ at the
largest $n$. First the small-prior binary case, then the skewed case with a flat prior."""),
        code("""for row in (rows[1], rows[0]):
    display(Image(case_pngs(row["results"].values())["calibration"]))"""),
        md("""## 3. Counterexamples: the search

Beyond the three cases, hypothesis searches $(p, n, k, a)$ for a violation, checks each candidate with
the exact oracle and shrinks what it finds to a minimal case."""),
        code("""for claim in ("eq12",) if small else ("eq12", "lemma3"):
    rec = search_claim(claim, budget=check_budget(budget), seed=0, max_examples=30)
    print(rec["summary"], f"({rec['evaluations']} exact evaluations)")"""),
        md("""## What to conclude

The numbers (printed by the cell below from the rows above):"""),
        code("""print(variance_summary(rows))"""),
        md("""* **Both variance bounds hold** on these cases when read with $\\langle\\nu\\rangle$: every ratio is below 1
  (the largest ones are printed above; eq. 11 comes closest at the smallest $n$) and they fall quickly
  with $n$. They do **not** hold dataset by dataset: a large share of
  datasets has its own $\\nu(D)$ below the variance (the `datasets with Var > 2 nu(D)` share), so the bound
  is a statement about the mean of $\\nu$.
* **Lemma 3 fails at small $n$ with small priors**: with $a = 0.1$, a dataset that is nearly a point mass has
  small $|\\hat\\zeta|$ and small $\\nu$, so it is declared known while $|\\langle\\hat\\zeta\\rangle|$ is still large; the
  Gaussian argument of the proof does not apply there. The `within delta from n = ...` part says from
  which $n$ on the test is calibrated on each case; the calibration figure shows the two margins side by side.
* The search finds minimal violations outside these cases (the lines of section 3): read them as the
  smallest settings where a user of the margin should not trust it.

From the command line: `zeta-verify lemmas --claim eq11 --claim eq12 --claim lemma3` runs the same checks
on the built-in table and writes these figures under `zeta-report/plots/`."""),
    ],
    str(HERE / "02_variance_and_calibration.ipynb"),
)

save(
    [
        md("""# 04 — Validate your own learner

**The question.** You have your own estimator of the transition probabilities (a different smoothing,
a shrinkage rule, a neural density) and want to use learning progress with it. Do the paper's lemmas
still hold for it: does its $\\langle\\hat\\zeta\\rangle$ vanish like $1/n^2$ (Lemma 1), does its model error vanish
(Lemma 2), is the known-test calibrated (Lemma 3)?

Any object with `predict(counts)` over the last axis is a learner (the core `Learner` protocol;
leave-one-out losses are refitted from `predict` unless it has its own `loo_losses`, which is then
checked against the refit). `verify.check_learner` runs the contract checks and the paper's lemma
checks and returns one record per check: `passed`, `failed`, `xfail` or `skipped`, with a message
that names the claim, the statistic, the bound, n and the seed. The Dirichlet-only constant $kC_1$
of Lemma 1 is skipped for other learners; the rate part of Lemma 1 applies to all.

The learners here come from `zeta_theory.example_learners` (their docstrings say which lemmas
should hold and why): the paper's Dirichlet learner, Good-Turing, a shrinkage estimator, and one
built to break Lemma 1, whose pseudo-count grows like $n^{0.8}$."""),
        code("""from IPython.display import Image, display

from verify.learner_checks import check_learner
from verify.reporting.figures import (case_pngs, learner_rate_summary, notebook_budget, plot_learner_rates,
                                      status_table, to_png)
from zeta_theory import DirichletLearner
from zeta_theory.example_learners import AddConstantLearner, GoodTuringLearner, ShrinkageLearner

small = notebook_budget() == "smoke"
budget = "quick" if small else notebook_budget()
learners = {
    "Dirichlet(a=1)": DirichletLearner(1.0),
    "Good-Turing": GoodTuringLearner(),
    "Shrinkage (Hausser-Strimmer)": ShrinkageLearner(),
    "add n^0.8 (too much smoothing)": AddConstantLearner(("power", 1.0, 0.8)),
}
if small:  # the test suite's smoke run: one correct and one broken learner
    learners = {k: learners[k] for k in ("Good-Turing", "add n^0.8 (too much smoothing)")}
claims = ["api", "lemma1", "lemma2"] if small else None  # smoke: the rate checks only
results = {label: check_learner(L, claims=claims, budget=budget, rng=0, on_fail=None) for label, L in learners.items()}
print(status_table(results))"""),
        md("""## 1. The rates, learner by learner

Left: $|\\langle\\hat\\zeta\\rangle|$ against $n$ on the binary rate case, with each learner's fitted exponent and
status, and a slope $-2$ reference. Right: the model error $E\\|\\hat T - T\\|_1$ that Lemma 2 needs to
vanish, with a slope $-1/2$ reference (the rate of a consistent estimator)."""),
        code("""display(Image(to_png(plot_learner_rates(results, case="rate-binary"))))
print(learner_rate_summary(results))"""),
        md("""## 2. A failing check, as the report draws it

The record of every lemma check carries the harness's result, so the figure of `zeta-verify lemmas`
can be drawn for it: here Lemma 1 for the learner with the growing pseudo-count, with its fit on the
asymptotic range against the slope $-2$ reference."""),
        code("""broken = {s.check: s for s in results["add n^0.8 (too much smoothing)"]}
display(Image(case_pngs([broken["lemma1_rate[rate-binary]"].result])["lemma1"]))"""),
        md("""## 3. A calibration failure

The shrinkage learner keeps the rate, but the margin $\\alpha\\sqrt\\nu$ of the known-test was derived for the
Dirichlet learner. Its Lemma 3 check on the three-point case, drawn as the report draws it: the
false-known rate against $\\delta$ (above the dotted diagonal the test declares state-actions known too
often) and the coverage of the margin. The smoke run checks the rates only and skips this."""),
        code("""shrink = {s.check: s for s in results.get("Shrinkage (Hausser-Strimmer)", [])}
calib = shrink.get("lemma3[calib-three]")
if calib is not None and calib.result is not None:
    print(calib.message[:300])
    display(Image(case_pngs([calib.result])["calibration"]))
else:
    print("not run at this budget (smoke: rate checks only)")"""),
        md("""## What to conclude

* The statuses and exponents above are the verdicts: a learner passes when every applicable check
  passed. The Dirichlet and Good-Turing learners keep the $n^{-2}$ rate.
* A pseudo-count growing like $n^{0.8}$ is still consistent, but only just: its bias falls like $n^{-0.2}$,
  so its model error decays so slowly (right panel) that the Lemma 2 check cannot tell it from a floor
  at this budget and reports it as skipped (inconclusive) rather than passed. Its bias also makes
  $\\langle\\hat\\zeta\\rangle$ decay like $n^{-1.4}$ asymptotically, not $n^{-2}$: the fitted exponents printed above
  are far above $-2$ and Lemma 1's rate fails on every rate case. A learner whose estimates converge can
  still break the exploration bonus.
* Outside the smoke budget the shrinkage learner keeps the rate but fails Lemma 3 on the three-point
  case (its line in the status table gives the excess of the false-known rate over $\\delta$ and the $n$):
  the margin $\\alpha\\sqrt\\nu$ is derived for the Dirichlet learner and need not be calibrated for another one.

`check_learner(..., on_fail="raise")` (the default) raises an `AssertionError` listing the failures;
`expected_failures={"lemma3[calib-three]": "why"}` turns a known failure into `xfail`;
`strict=True` counts undecided lemma checks as failures. From the command line:
`zeta-verify learner mymodule:MyLearner` (add `--strict` for a CI gate)."""),
        md("""## In your own test suite

The pytest plugin (entry point `zeta_verify`; from a source checkout `-p verify.pytest_plugin`) gives every check its
own test id, like scikit-learn's `parametrize_with_checks`. The cell writes such a test file and
runs it in a separate pytest process."""),
        code('''import pathlib, subprocess, sys, tempfile

from verify.pytest_plugin import plugin_args

test_file = """
from verify.pytest_plugin import parametrize_with_lemma_checks
from zeta_theory.example_learners import GoodTuringLearner

@parametrize_with_lemma_checks(GoodTuringLearner(), claims=["api", "lemma2"], cases=None)
def test_lemmas(learner, check):
    check(learner)
"""
with tempfile.TemporaryDirectory() as tmp:
    pathlib.Path(tmp, "test_my_learner.py").write_text(test_file)
    # plugin_args(): "-p verify.pytest_plugin" unless the zeta_verify entry point is installed
    run = subprocess.run([sys.executable, "-m", "pytest", *plugin_args(), "-v", "--color=no", "-p", "no:cacheprovider",
                          "test_my_learner.py"], cwd=tmp, capture_output=True, text=True)
lines = run.stdout.strip().splitlines()
summary = lines[-1].split(" in ")[0] + " ="  # without the wall time, so reruns do not differ
print("\\n".join([line.rsplit(" [", 1)[0].strip() for line in lines if "::" in line] + [summary]))'''),
    ],
    str(HERE / "04_validate_your_estimator.ipynb"),
)

save(
    [
        md("""# 03 — The paper's experiments: the grid world and Figure 1

**The question.** Section 4 of Lopes et al. (NIPS 2012) claims that exploring by empirically estimated
learning progress (zeta-R-MAX, zeta-EB) matches R-MAX and BEB when their assumptions hold, and beats them
when the assumptions are violated or the world changes. Does a faithful re-implementation reproduce
Figure 1?

The paper compares zeta-R-MAX and zeta-EB with R-MAX, BEB and epsilon-greedy on a 5x5 grid world, in three
experiments: correct assumptions (Figure 1b), violated assumptions (1c) and a change of dynamics at 30% of
the run (1d). Everything below is computed by `zeta_theory.rl.gridworld` and by `zeta-verify experiments`
(`verify.cli.experiments`), called from here; the notebook picks the budget. `ZETA_NOTEBOOK_BUDGET=smoke`
(the test suite) runs 3 runs of 300 steps, which is far too short for the claims: read the verdicts of
such a run as a demonstration of the pipeline, not as results. The default budget is the paper's
(20 runs, 3000 steps)."""),
        code("""import json, pathlib, tempfile

from IPython.display import Image, display

from verify.cli import main as zeta_verify
from verify.reporting.figures import notebook_budget, plot_final_errors, to_png
from verify.claims.experiments import property_share
from zeta_theory.rl import gridworld, make_gridworld

budget = notebook_budget()
runs, steps = (3, 300) if budget == "smoke" else (20, 3000)
mdp = make_gridworld()  # the default instance: its own seed, separate from the agents' noise
print(f"budget {budget}: {runs} runs x {steps} steps; instance seed {gridworld.DEFAULT_INSTANCE_SEED}, "
      f"reading {gridworld.DEFAULT_READING!r}")
print("optimal policy from the start avoids the noisy and negative cells:", gridworld.has_property(mdp))
print("row entropies (nats):", {k: round(v, 3) if isinstance(v, float) else v
                                for k, v in gridworld.row_entropy_report(mdp).items()})"""),
        md("""## 1. The environment

The concentration of the Dirichlet rows: the paper says 0.1 for the noisy cells and 1.0 for the others,
which read literally makes the "noisy" cells the least noisy (lower entropy). The toolkit offers both
readings (`reading="literal"` or `"swapped"`); the default and the published replication's instance use
the swapped one. Only a small share of random instances has the paper's stated property:"""),
        code("""n_inst = 50 if budget == "smoke" else 1000
for reading in ("swapped", "literal"):
    share = property_share(n_inst, reading=reading)
    print(f"{reading:8s}: {share.count}/{share.n} instances with the property, "
          f"95% CI [{share.low:.3f}, {share.high:.3f}]")"""),
        md("""## 2. Figure 1 and the claims

`zeta-verify experiments` runs the three experiments for all five agents (runs in lockstep), writes
`results.json`, CSVs, the figures (`--all-plots`: the secondary ones too) and `report.md`. The claims table scores each of the paper's claims
from the data (final error against 2% of $V^*(s_I)$, with a 95% bootstrap interval across runs)."""),
        code("""out = pathlib.Path(tempfile.mkdtemp(prefix="zeta-experiments-"))
status = zeta_verify(["experiments", "--runs", str(runs), "--steps", str(steps), "--seed", "0", "--out", str(out),
                      "--all-plots", "--no-progress"])
results = json.loads((out / "results.json").read_text())
print("exit status", status, "| files:", ", ".join(sorted(p.name for p in out.iterdir())))
for e, exp in results["experiments"].items():
    for c in exp["claims"]["model_error"]:
        per = "; ".join(f"{r['agent']} {r['final_error_mean']:.2f}" for r in c["per_agent"])
        print(f"{c['id']}: {c['verdict']:15s} {c['claim']}  [{per}]")"""),
        md("""The grid the agents explore (`environment.png`): noisy cells, the negative cells, the goal, and the optimal
policy's most likely path from the start."""),
        code("""display(Image(str(out / "environment.png")))"""),
        md("""Figure 1 (`figure1_model_error.png`): the policy value error of the policy planned on each agent's learned
model, mean and one standard deviation across runs, one panel per experiment (the dashed line in
experiment 3 is the change). The same for the agents' own (optimistic) policies is in
`figure1_agent_error.png`."""),
        code("""display(Image(str(out / "figure1_model_error.png")))"""),
        md("""The verdicts of the convergence claims come from the final errors: per agent the mean over runs of
its error on the last 10% of the steps, with a 95% bootstrap interval across runs, against the
tolerance (2% of $|V^*(s_I)|$, dashed). An interval entirely left of the line: converged; entirely
right: did not; across it: inconclusive."""),
        code("""display(Image(to_png(plot_final_errors(results))))"""),
        md("""## What to conclude

The verdicts are computed from this run; the cell below restates each claim with the evidence flags
that say when a verdict follows from the setup rather than from the data (for instance R-MAX marking
every pair known at step 0 under the wrong prior with pseudo-counts on every successor, or the floor that
epsilon random actions put under an acting-policy error). At the smoke budget none of this is evidence
(too few runs and steps). The verdicts depend on readings the paper leaves open: docs/experiment-readings.md
gives the defaults (eq. 2's reward replacement, optimistic initial values for never-tried pairs), the
wrong-prior readings, experiment 3's treatment of a negative zeta and the replication preset, with the
measured effect of each. `results.json` and `report.md` in the output folder carry every number, the
tolerance sensitivity and the seeds."""),
        code("""for e, exp in results["experiments"].items():
    for c in exp["claims"]["model_error"]:
        flags = [f["text"] + (" (decides the verdict)" if f["decides"] else "") for f in c.get("evidence", [])]
        print(f"{c['id']}: {c['verdict']}" + ("".join(f"\\n    - {t}" for t in flags) if flags else ""))"""),
    ],
    str(HERE / "03_paper_experiments.ipynb"),
)

save(
    [
        md("""# 05 — Validate a learning-progress estimator

**The question.** The paper's lemmas are about its progress estimator $\\hat\\zeta$ and its variance
proxy $\\nu$. If you replace the estimator (an approximation, another cross-validation scheme, another
variance proxy), which of the lemmas still hold, and where exactly does each one break?

Notebook 04 validates a new *learner* behind the paper's $\\hat\\zeta$. Here the *progress estimator*
itself changes: any object with `estimate(head, tail)` returning `(zeta_hat, nu)` (the core
`ProgressEstimator` protocol, `zeta_theory.progress`) is checked by `verify.check_estimator` against
Lemma 1 (the rate of $\\langle\\hat\\zeta\\rangle$), eq. 12 ($\\mathrm{Var}\\,\\hat\\zeta \\le 2\\langle\\nu\\rangle$, with the
estimator's own $\\nu$), eq. 11 (when it has a `loss`), Lemma 2 (when it has a `learner`) and Lemma 3
(the calibration of $\\hat\\zeta + \\alpha\\sqrt\\nu$). Every value is exact: the (head, tail) count vectors are
enumerated and the estimator is called on all of them at once.

Side by side with the paper's estimator (`PaperEstimator`, eq. 7 exact form): the in-sample
approximation of eq. 7 (right-hand side, no refit per sample) and a jackknife variance proxy in
place of $\\nu$ (`zeta_theory.example_estimators`; their docstrings say which lemmas should hold and
why). `ZETA_NOTEBOOK_BUDGET=smoke` (the test suite) checks fewer claims."""),
        code("""from IPython.display import Image, display

from verify import check_estimator
from verify.cases import Case
from verify.reporting.figures import format_table, notebook_budget, plot_estimator_convergence, status_table, to_png
from zeta_theory import PaperEstimator
from zeta_theory.example_estimators import InSampleEstimator, JackknifeEstimator

small = notebook_budget() == "smoke"
budget = "quick" if small else notebook_budget()
estimators = {
    "paper (eq. 7)": PaperEstimator(),
    "in-sample (eq. 7, rhs)": InSampleEstimator(),
    "jackknife nu": JackknifeEstimator(),
}
claims = ["lemma1", "eq12", "lemma3"] if small else None  # smoke: the three panels only
results = {label: check_estimator(E, claims=claims, budget=budget, rng=0, on_fail=None) for label, E in estimators.items()}
print(status_table(results))"""),
        code(
            """display(Image(to_png(plot_estimator_convergence(results, rate_case="rate-binary", calib_case="calib-three"))))"""
        ),
        md("""The same three panels on a three-successor rate case and a binary calibration case:"""),
        code(
            """display(Image(to_png(plot_estimator_convergence(results, rate_case="rate-three", calib_case="calib-binary"))))"""
        ),
        md("""**Reading.** Left: $n^2\\langle\\hat\\zeta\\rangle$ levels off for all three, so Lemma 1's rate holds; the
in-sample approximation converges to the same limit as the exact form ($k C_1 = 0.5$ here; the
jackknife has the paper's $\\hat\\zeta$ and lies on top of it). Its approximation error is of higher
order, which is what eq. 7 claims, but only for the mean: per dataset the in-sample $\\hat\\zeta$ is a
second-order quantity (close to $KL(\\hat T \\| \\hat T^{-k})$), whose variance is $O(1/n^4)$ where the exact
form's is $\\approx k\\sigma^2/n^2$. Middle: eq. 12 is loose for the paper's $\\nu$ and the in-sample
spread (both estimate the variance of one sample's loss, $\\sigma^2$). The jackknife estimates $\\mathrm{Var}\\,\\hat\\zeta$ itself and
*fails*: with $k = 1$ its tail term is 0, so the ratio grows like $n$. Right: Lemma 3 holds for all
three on this case (with the jackknife at $k = 2$ the margin is a real confidence bound, but
$|\\langle\\hat\\zeta\\rangle| = O(1/n^2)$ stays far inside it).

Why the jackknife fails, and from which $k$ it stops failing: the delete-one jackknife assumes each
group enters through its mean, but $\\hat\\zeta$ depends on its tail through a sum (deleting a tail
sample shortens the tail), so the tail term comes out $((k-1)/k)^2$ too small and the eq. 12 ratio
tends to $k^2 / (2(k-1)^2)$: 2 at $k = 2$, 1.125 at $k = 3$, below 1 from $k = 4$. Measured:"""),
        code("""ks = (1, 2, 4) if small else (1, 2, 3, 4, 8)
cases = [Case(f"jackknife-k{k}", p=(0.8, 0.2), k=k, n=(64, 256, 1024, 4096), claims=("eq12",)) for k in ks]
sweep = check_estimator(JackknifeEstimator(), claims=["eq12"], cases=cases, budget=budget, rng=0, on_fail=None)
rows = [
    {
        "k": c.k,
        "status": s.status,
        "ratio at n=4096": s.result.details["ratio_at_largest_n"],
        "predicted limit": c.k**2 / (2 * (c.k - 1) ** 2) if c.k > 1 else float("inf"),
        "smallest failing n": (s.result.counterexample or {}).get("n"),
    }
    for c, s in zip(cases, sweep)
]
print(format_table(rows))"""),
        md("""## Your own estimator

From the API: `check_estimator(MyEstimator())` (raises an `AssertionError` listing the failures;
`on_fail=None` returns the records; `expected_failures={"eq12": "why"}` turns a known failure into
`xfail`). From the command line: `zeta-verify estimator mymodule:MyEstimator` (the options and exit
status of `zeta-verify learner`; the report goes to `./zeta-estimator-report`). In a test suite:
`@parametrize_with_estimator_checks([MyEstimator()])` on `def test_lemmas(estimator, check): check(estimator)`.
docs/estimators.md has the measured verdicts of every example estimator."""),
        md("""## What to conclude

The verdicts of this run, per estimator (computed above, not typed in): an estimator passes a lemma
only where every case of that lemma passed; a failed check names its smallest failing case."""),
        code("""from verify.reporting.figures import status_counts

for label, sts in results.items():
    failed = sorted({s.check.split("[")[0] for s in sts if s.status == "failed"})
    print(f"{label}: {status_counts(sts)}; lemmas with a failure: {', '.join(failed) or 'none'}")
failing = [r["k"] for r in rows if r["status"] == "failed"]
print(f"jackknife nu fails eq. 12 at k = {failing} (ratio above 1 at the largest n), as k^2 / (2 (k-1)^2) > 1 predicts")"""),
    ],
    str(HERE / "05_validate_a_progress_estimator.ipynb"),
)
save(
    [
        md("""# 06 — Likelihood models: validating a continuous learner's progress estimate

**The question.** The paper states its estimator for any learner that minimises a loss (Section 3).
For a regular model fitted by maximum likelihood, Takeuchi's correction predicts the constant of
Lemma 1 from the model itself:

$$n^2\\langle\\hat\\zeta\\rangle \\to \\frac{k}{2}\\,\\mathrm{tr}(J^{-1}K)\\qquad(= k d / 2 \\text{ when well specified}),$$

$J$ the expected Hessian of the negative log-likelihood at the pseudo-true parameter, $K$ the
expected outer product of its score. Does the measured $n^2\\langle\\hat\\zeta\\rangle$ reach it for a
Gaussian (mean and variance) on Gaussian data ($\\mathrm{tr} = 2$), on Laplace data (misspecified:
$\\mathrm{tr} = 3.5$), a Poisson rate ($\\mathrm{tr} = 1$), a linear-Gaussian regression with two
features ($\\mathrm{tr} = 3$) and the paper's Dirichlet learner ($\\mathrm{tr} = S - 1$)? And what do
the variance bounds of eqs. 11-12 do for each?

**How.** Every likelihood claim of `verify.claims.likelihood` (`LIKELIHOOD_CLAIMS`: Lemma 1's rate
and constant, eqs. 11 and 12, Lemma 3's calibration, Lemma 2's certificate) on the cases of
`likelihood_cases()`, the five sharing one Monte-Carlo sample per case and $n$, with control
variates of mean zero (there is no enumeration of continuous data). The constant is extrapolated
by a weighted fit $n^2\\langle\\hat\\zeta\\rangle = L + b/n$; it *holds* when the whole interval of
$L$ lies within 5% of the prediction, *fails* when $L$ is significantly more than 5% off, and is
*inconclusive* otherwise (its calibration: docs/calibration.md).
`ZETA_NOTEBOOK_BUDGET=smoke` (used by the test suite) runs fewer datasets on a shorter grid."""),
        code("""import dataclasses

from IPython.display import Image, display

from verify.cases import get_budget
from verify.claims.likelihood import LIKELIHOOD_CLAIMS, likelihood_cases
from verify.figures.likelihood import plot_likelihood_convergence, plot_likelihood_variance
from verify.reporting.figures import format_table, notebook_budget, to_png
from verify.samplers import SampleCache

budget = notebook_budget()
small = budget == "smoke"
b = dataclasses.replace(get_budget("quick"), mc_replicates=1500 if small else 20_000)
cases = likelihood_cases(long=not small)
if small:
    cases = [dataclasses.replace(c, n=c.n[:5]) for c in cases[:4]]
labels = {"lik-gauss-k1": "Gaussian on Gaussian, k=1", "lik-laplace-k2": "Gaussian on Laplace, k=2",
          "lik-poisson-k1": "Poisson, k=1", "lik-regression-k1": "regression p=2, k=1",
          "lik-categorical-k2": "Dirichlet, 3 categories, k=2"}
print("claims:", ", ".join(f"{c.name} ({c.statement.split(':')[0]})" for c in LIKELIHOOD_CLAIMS))
progress, cv_var, zeta_var, calib, cert = (c.name for c in LIKELIHOOD_CLAIMS)
rows, conv, var, results = [], {}, {}, {}
for case in cases:
    cache = SampleCache(case, b, 7)  # one sample per n, shared by the five claims
    res = results[case.name] = {c.name: c.check(case, budget=b, cache=cache) for c in LIKELIHOOD_CLAIMS}
    c = res[progress].details["constant"]
    lo, hi = c.get("limit_ci", (float("nan"),) * 2)
    rows.append({"case": labels[case.name], "tr(J^-1 K)": c["trace"], "(k/2) tr": c["limit"],
                 "extrapolated": c.get("limit_estimate"), "CI": f"[{lo:.4g}, {hi:.4g}]",
                 "in CI": lo <= c["limit"] <= hi, "constant": c["verdict"], "rate": res[progress].details["rate"]["verdict"],
                 "eq. 11": res[cv_var].verdict, "eq. 12": res[zeta_var].verdict, "Lemma 3": res[calib].verdict,
                 "Lemma 2": res[cert].verdict})
    conv[labels[case.name]] = res[progress].details["curves"][progress]
    var[labels[case.name]] = {"cv": res[cv_var].details["curves"][cv_var], "zeta": res[zeta_var].details["curves"][zeta_var]}
print(format_table(rows))"""),
        md("""$n^2\\langle\\hat\\zeta\\rangle$ divided by its predicted limit, with its interval (1.96 standard errors
after the control variates); 1 is the prediction, the grey band within 5% of it:"""),
        code("""display(Image(to_png(plot_likelihood_convergence(conv))))"""),
        md("""**Reading.** Every curve starts above 1 (the $O(1/n)$ correction is positive at small $n$: the
variance estimate is biased and the leave-one-out fits use $n - 1$ points) and settles on the
prediction, the misspecified Laplace case on $1.75k$, not on the $k$ a count of parameters would
give. The control variates keep the interval about as narrow at the largest $n$ as at the smallest,
where the plain Monte-Carlo error of $n^2\\hat\\zeta$ grows like $\\sqrt n$.

Eqs. 11-12 for the same cases (bound 1):"""),
        code("""display(Image(to_png(plot_likelihood_variance(var))))"""),
        md("""What the bounds do for each case: the largest ratio over the grid, where it is, and the ratio
at the largest $n$:"""),
        code("""bounds = []
for name, res in results.items():
    for claim in (cv_var, zeta_var):
        curve = res[claim].details["curves"][claim]
        worst = max(curve, key=lambda row: row["ratio"])
        bounds.append({"case": labels[name], "bound": res[claim].details["bound"], "largest ratio": worst["ratio"],
                       "at n": worst["n"], f"ratio at n = {curve[-1]['n']}": curve[-1]["ratio"], "verdict": res[claim].verdict})
print(format_table(bounds))"""),
        md("""Both bounds hold with a wide margin here, and the margin grows with $n$: $\\mathrm{Var}\\,CV$ is of
order $\\nu/n$ and $\\mathrm{Var}\\,\\hat\\zeta$ of order $k\\nu/n^2$, so the ratios fall like $1/n$ and $1/n^2$
and the largest sits at the smallest $n$ (here $n = 10$). The categorical learner has the largest
eq. 11 ratio, the misspecified Laplace case the largest eq. 12 ratio (its losses have the heaviest
tails); at the largest $n$ every case's eq. 11 ratio is about $1/n$. A failing bound would name its smallest failing $n$
(`details["smallest_failing_n"]`); eq. 12 does fail for the Gaussian learner at $n - k \\le 6$, below
this grid, where $\\mathrm{Var}\\,\\hat\\zeta$ is infinite (docs/likelihood-models.md).

Lemma 2's certificate: the exponent of the model error $E\\|\\hat\\theta - \\theta^*\\|_1$ in $n$ on the upper
half of the grid (bound $-0.1$), beside the exponent of $|\\langle\\hat\\zeta\\rangle|$:"""),
        code("""print(format_table([{"case": labels[name], "error exponent": res[cert].statistic,
                     "CI": "[{:.4g}, {:.4g}]".format(*res[cert].ci),
                     "zeta exponent": res[cert].details.get("zeta_exponent"), "verdict": res[cert].verdict}
                    for name, res in results.items()]))"""),
        md("""The parameters of every reference model converge like $n^{-1/2}$ (the misspecified Laplace case
to its KL projection), while $|\\langle\\hat\\zeta\\rangle|$ falls like $n^{-2}$: a small progress certifies a
small model error.

## Your own model

A model defined by `fit` and `logpdf` alone (no closed-form leave-one-out, no closed-form trace):
the toolkit refits it once per left-out sample and differentiates `logpdf` numerically for
$\\mathrm{tr}(J^{-1}K)$."""),
        code("""from types import SimpleNamespace

import numpy as np

from verify import check_learner
from verify.cases import LawCase

my_gaussian = SimpleNamespace(  # any object with fit and logpdf
    fit=lambda data: {"mu": data.mean(-1), "s2": data.var(-1)},
    logpdf=lambda m, x: -0.5 * np.log(2 * np.pi * m["s2"][..., None]) - (x - m["mu"][..., None]) ** 2 / (2 * m["s2"][..., None]),
)
mine = [LawCase("mine-laplace", law={"law": "laplace"}, model=my_gaussian, k=1, n=(12, 24, 48, 96, 192)[: 3 if small else 5])]
statuses = check_learner(my_gaussian, cases=mine, budget=dataclasses.replace(b, mc_replicates=500 if small else 8000),
                         rng=0, on_fail=None)
for s in statuses:
    print(s.status, "-", s.message[:150])"""),
        md("""## What to conclude

Computed above, not typed in:"""),
        code("""inside = [r["case"] for r in rows if r["in CI"]]
held = [r["case"] for r in rows if r["constant"] == "holds"]
print(f"(k/2) tr(J^-1 K) lies inside the interval of the extrapolated n^2 <zeta_hat> for {len(inside)} of {len(rows)} cases")
print(f"the constant holds (interval within 5%) for {len(held)}: {', '.join(held) or 'none'};",
      f"fails for {sum(r['constant'] == 'fails' for r in rows)}; the others' intervals are wider than 5%")
print("eqs. 11-12 hold on", sum(r["eq. 11"] == r["eq. 12"] == "holds" for r in rows), "of", len(rows), "cases;",
      "Lemma 3 on", sum(r["Lemma 3"] == "holds" for r in rows), "; Lemma 2 on", sum(r["Lemma 2"] == "holds" for r in rows))"""),
    ],
    str(HERE / "06_likelihood_models.ipynb"),
)
print("built")
