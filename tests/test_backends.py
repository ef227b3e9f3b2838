"""The engine and planner vocabulary (zeta_theory.rl.backends): numba loaded only when a compiled
run starts, the compiled engine present where it is expected (CI, the test extra), the old
spellings accepted with a DeprecationWarning that names the new one."""

import importlib.util
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

from zeta_theory.rl import backends
from zeta_theory.rl.agents import LockstepAgent, RMax
from zeta_theory.rl.experiments import ExperimentConfig
from zeta_theory.rl.planning import IncrementalPI

_NO_NUMBA = """
import sys
{imports}
loaded = sorted(m for m in sys.modules if m == "numba" or m.startswith("numba."))
assert not loaded, loaded
"""


@pytest.mark.parametrize(
    "imports",
    [
        "import zeta_theory.rl",
        "import verify",
        "import verify.claims.builtin",
        "import zeta_theory.rl.engine, zeta_theory.rl.experiments, zeta_theory.rl.pac",
        # an agent that plans with the python engine, or with the reference planner, needs no compiler
        "from zeta_theory.rl import LockstepAgent, RMax\n"
        "LockstepAgent(3, 2, RMax(m=1), seeds=[0], engine='python').plan()\n"
        "LockstepAgent(3, 2, RMax(m=1), seeds=[0], planner='reference').plan()",
    ],
)
def test_numba_is_not_imported_until_a_compiled_run_starts(imports):
    code = _NO_NUMBA.format(imports=imports)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=os.environ.copy())
    assert out.returncode == 0, out.stderr


def test_the_lazy_import_test_bites():
    """A compiled run does import numba (where it is installed), and the check sees it."""
    if importlib.util.find_spec("numba") is None:
        pytest.skip("numba is not installed")
    code = _NO_NUMBA.format(imports="from zeta_theory.rl.backends import compiled_available\ncompiled_available()")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=os.environ.copy())
    assert out.returncode != 0 and "numba" in out.stderr


def _expectation(numba_installed: bool, why: str | None, ci: bool) -> str | None:
    """What is wrong with the compiled engine's presence (None: nothing): numba importable but the
    compiled module fell back, or a CI run (which installs the test extra, numba included) without it."""
    if numba_installed and why is not None:
        return f"numba is installed but the compiled engine fell back to python: {why}"
    if ci and why is not None:
        return f"CI installs the test extra (numba) but the compiled engine is unavailable: {why}"
    return None


def test_the_compiled_engine_is_there_where_it_is_expected():
    """Fails (does not skip) when numba is importable but the compiled module cannot be built (a
    numba release without the private internals it uses), and under CI without numba: the
    compiled engine's tests would otherwise skip and CI stay green with the compiled path untested."""
    ci = os.environ.get("CI", "").strip().lower() in ("1", "true", "yes")
    problem = _expectation(importlib.util.find_spec("numba") is not None, backends.compiled_unavailable_reason(), ci)
    if problem is not None:
        pytest.fail(problem)


def test_the_expectation_check_bites():
    assert _expectation(True, None, True) is None
    assert _expectation(False, "numba is not installed", False) is None
    assert "fell back" in _expectation(True, "AttributeError: no _LAPACK", False)
    assert "CI" in _expectation(False, "numba is not installed", True)


def test_a_numba_without_its_internals_falls_back_with_the_reason():
    """The graceful fallback for users: a numba whose private LAPACK internals are gone leaves the
    compiled module importable, unavailable, with the reason named."""
    if importlib.util.find_spec("numba") is None:
        pytest.skip("numba is not installed")
    code = (
        "import sys, types\n"
        "import numba\n"
        "sys.modules['numba.np.linalg'] = types.ModuleType('numba.np.linalg')  # without _LAPACK\n"
        "from zeta_theory.rl import backends\n"
        "print(backends.compiled_available())\n"
        "print(backends.compiled_unavailable_reason())\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=os.environ.copy())
    assert out.returncode == 0, out.stderr
    available, reason = out.stdout.strip().splitlines()
    assert available == "False"
    assert "could not be built" in reason and "ImportError" in reason and "_LAPACK" in reason


# ----------------------------------------------------------------------------- the vocabulary
@pytest.mark.parametrize(
    "given, want",
    [
        (dict(), (None, None)),
        (dict(planner="pi", engine="auto"), ("pi", "auto")),
        (dict(planner="vi", engine="python"), ("vi", "python")),
        (dict(planner="reference", engine="compiled"), ("reference", "compiled")),
    ],
)
def test_current_spellings_pass_without_a_warning(given, want):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert backends.resolve(**given) == want


@pytest.mark.parametrize(
    "given, want, new",
    [
        (dict(engine="numpy"), (None, "python"), "engine='python'"),
        (dict(engine="numba"), (None, "compiled"), "engine='compiled'"),
        (dict(planner="pi-numpy"), ("pi", "python"), "planner='pi', engine='python'"),
        (dict(planner="pi-numpy", engine="auto"), ("pi", "python"), "planner='pi', engine='python'"),
        (dict(planner="pi-numpy", engine="numpy"), ("pi", "python"), "planner='pi', engine='python'"),
    ],
)
def test_old_spellings_map_with_a_deprecation_warning_naming_the_new(given, want, new):
    with pytest.warns(DeprecationWarning, match="deprecated") as rec:
        assert backends.resolve(**given, where="here") == want
    assert any(new in str(w.message) and "here" in str(w.message) for w in rec)


@pytest.mark.parametrize(
    "given, match",
    [
        (dict(engine="fast"), "engine='fast' must be one of"),
        (dict(planner="pi-numba"), "planner='pi-numba' must be one of"),
        (dict(planner="pi-numpy", engine="compiled"), "contradicts engine='compiled'"),
    ],
)
def test_unknown_or_contradictory_spellings_are_refused(given, match):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        with pytest.raises(ValueError, match=match):
            backends.resolve(**given)


def test_every_entry_point_takes_the_old_spellings():
    with pytest.warns(DeprecationWarning, match="planner='pi', engine='python'"):
        ag = LockstepAgent(3, 2, RMax(m=1), seeds=[0], planner="pi-numpy")
    assert (ag.planner, ag.engine) == ("pi", "python")
    assert ag.params()["planner"] == "pi"  # results files get the new spelling
    with pytest.warns(DeprecationWarning, match="engine='python'"):
        ag = LockstepAgent(3, 2, RMax(m=1), seeds=[0], engine="numpy")
    assert ag.engine == "python"
    with pytest.warns(DeprecationWarning, match="planner='pi', engine='python'"):
        cfg = ExperimentConfig(planner="pi-numpy")
    assert (cfg.planner, cfg.engine) == ("pi", "python")
    T = np.full((1, 2, 2, 2), 0.5)
    with pytest.warns(DeprecationWarning, match="engine='python'"):
        inc = IncrementalPI(T, np.zeros((1, 2, 2)), 0.9, np.zeros((1, 2), dtype=int), engine="numpy")
    assert inc.engine == "python"
    with pytest.raises(ValueError, match="planner='pi' only"):
        LockstepAgent(3, 2, RMax(m=1), seeds=[0], planner="vi", engine="compiled")


def test_an_agent_planned_in_python_uses_the_numpy_planner_and_python_steps():
    from zeta_theory.rl import engine

    ag = LockstepAgent(3, 2, RMax(m=1), seeds=[0], engine="python")
    ag.plan()
    assert ag._inc is not None and ag._inc.engine == "python"
    assert "engine='python'" in engine.unsupported(ag) or not backends.compiled_available()


# ----------------------------------------------------------------------------- named records
def test_no_positional_reads_of_the_kernels_records():
    """The twins' state is read by field name (NamedTuples), in the kernels and in python: no
    ``ag[3]``-style reads remain (the bit-identity tests of tests/test_engine.py check the values)."""
    import re
    from pathlib import Path

    import zeta_theory.rl as rl

    names = r"(?:ag|pr|tr|inc|minc|mc|pm|ev|ev_m|ev_a|events|loop|state|out)"
    pattern = re.compile(rf"(?<![\w.])(?:self\.)?{names}\[\d+\]")
    found = {}
    for path in sorted(Path(rl.__file__).parent.glob("*.py")):
        hits = [i + 1 for i, line in enumerate(path.read_text().splitlines()) if pattern.search(line)]
        if hits:
            found[path.name] = hits
    assert not found, found
    assert pattern.search("x = ag[3]") and pattern.search("self.pr[1]")  # the pattern bites


def test_the_records_are_named_tuples_of_the_kernels_fields():
    from zeta_theory.rl import _compiled
    from zeta_theory.rl.agents import LockstepAgent, RMax

    ag = LockstepAgent(3, 2, RMax(m=1), seeds=[0, 1], engine="python")
    ag.plan()
    st = ag._inc.kernel_state()
    assert isinstance(st, _compiled.PlannerState)
    assert st.policy is ag._inc.policy and st.r_prev is ag._inc.r
    assert st.stats.shape == (len(_compiled.KERNEL_STATS),)
