"""Test configuration: the hypothesis profiles of the zeta-verify pytest plugin, and an opt-in CPU report.

``ci`` (the default under ``CI=true``) is derandomised with no example database, so a CI run
cannot flake; ``dev`` is hypothesis' default; ``thorough`` draws many more examples. Choose one
with ``ZETA_HYPOTHESIS_PROFILE``. The profiles are defined once, in ``verify.pytest_plugin``.

``--cpu-report PATH`` (or ``ZETA_TEST_CPU_REPORT=PATH``) writes, per test, the CPU time it cost:
this process's ``time.process_time()`` over the test's set-up, call and tear-down, plus the user +
system time of the child processes reaped meanwhile (``RUSAGE_CHILDREN``: CLI subprocesses,
notebook kernels, the docs build, pool and Dask workers). Wall time on a shared machine measures
the neighbours; CPU time measures the test. The table is sorted, most expensive first, with the
totals of the run (this process's own CPU from its start, and all reaped children's) at the end.
Module- and session-scoped fixtures are charged to the first test that uses them. The last column
names the compiled kernels (numba dispatchers of ``zeta_theory.rl._compiled``) first used in the test:
compiled there, or loaded from numba's cache. The default suite should name none: numba's first
compile of the engine costs tens of seconds of CPU in a clean clone, so the tests that run it are
``full``.

Markers (pyproject.toml): ``slow`` (long sweeps, false-fail rates) and ``full`` (the compiled engine,
the docs build, the notebooks, signals, Dask clusters and pool workers, subprocess variants of what
is tested in process) are deselected by default; CI runs them after the default suite with
``-m "full or slow"``. A decorator marks every parametrization of a test; :data:`FULL_PARAMS` marks
single ones.
"""

from __future__ import annotations

import os
import resource
import sys
import time
from pathlib import Path

import pytest

from verify.pytest_plugin import load_hypothesis_profile, register_hypothesis_profiles

register_hypothesis_profiles()
load_hypothesis_profile()

CPU_REPORT_ENV = "ZETA_TEST_CPU_REPORT"
_cpu: dict[str, tuple[float, float, list[str]]] = {}  # nodeid -> (own CPU, children's CPU, kernels first used)

#: single parametrizations in the full suite (those that run the compiled engine)
FULL_PARAMS = frozenset(
    {
        "tests/test_docs.py::test_python_examples_run_and_print_what_they_say[experiment-readings.md]",
    }
)


@pytest.hookimpl(tryfirst=True)  # before ``-m`` deselects
def pytest_collection_modifyitems(config, items) -> None:
    for item in items:
        if item.nodeid in FULL_PARAMS:
            item.add_marker(pytest.mark.full)


def pytest_addoption(parser) -> None:
    parser.addoption(
        "--cpu-report",
        default=None,
        metavar="PATH",
        help=f"write each test's CPU time (own + reaped children's) to PATH, sorted; also {CPU_REPORT_ENV}=PATH",
    )


def _report_path(config) -> str | None:
    return config.getoption("cpu_report") or os.environ.get(CPU_REPORT_ENV) or None


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _kernels_used() -> set[str]:
    """The compiled kernels with at least one signature in this process (without importing anything)."""
    mod = sys.modules.get("zeta_theory.rl._compiled")
    if mod is None:
        return set()
    return {
        name
        for name, obj in vars(mod).items()
        if hasattr(obj, "py_func") and hasattr(obj, "signatures") and len(obj.signatures) > 0
    }


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    if _report_path(item.config) is None:
        yield
        return
    used0, own0, kids0 = _kernels_used(), time.process_time(), _children_cpu()
    yield
    own, kids = time.process_time() - own0, _children_cpu() - kids0
    _cpu[item.nodeid] = (own, kids, sorted(_kernels_used() - used0))


def pytest_sessionfinish(session, exitstatus) -> None:
    path = _report_path(session.config)
    if path is None or not _cpu:
        return
    rows = sorted(_cpu.items(), key=lambda kv: -(kv[1][0] + kv[1][1]))
    kernels = sorted(_kernels_used())
    tests_own = sum(o for o, _, _ in _cpu.values())
    tests_kids = sum(k for _, k, _ in _cpu.values())
    own, kids = time.process_time(), _children_cpu()
    lines = [f"{'total':>9} {'own':>9} {'children':>9}  test (CPU seconds)  [compiled kernels first used]"]
    lines += [
        f"{o + k:9.3f} {o:9.3f} {k:9.3f}  {nodeid}" + (f"  {kern}" if kern else "") for nodeid, (o, k, kern) in rows
    ]
    lines += [
        f"# {len(rows)} tests: {tests_own + tests_kids:.1f} s CPU in tests ({tests_own:.1f} own, {tests_kids:.1f} children)",
        f"# whole run so far: {own + kids:.1f} s CPU ({own:.1f} this process, {kids:.1f} reaped children)",
        f"# compiled kernels used in this process: {', '.join(kernels) or 'none'}",
    ]
    Path(path).write_text("\n".join(lines) + "\n")
