"""The plugin loads under either name with the entry point installed: ``-p verify.pytest_plugin`` (as
a source checkout spells it) does not crash pytest with "Plugin already registered under a different
name" after ``pip install -e .``, and ``-p zeta_verify`` names the entry point."""

import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from verify import pytest_plugin

ROOT = Path(__file__).resolve().parents[1]


class _Manager:
    """The part of pytest's plugin manager the hook uses."""

    def __init__(self, names):
        self.names, self.blocked = dict(names), set()

    def get_name(self, plugin):
        return next((n for n, p in self.names.items() if p is plugin), None)

    def get_plugin(self, name):
        return self.names.get(name)

    def is_blocked(self, name):
        return name in self.blocked

    def set_blocked(self, name):
        self.blocked.add(name)


def test_registered_by_module_name_it_blocks_the_entry_point_name():
    m = _Manager({"verify.pytest_plugin": pytest_plugin})
    pytest_plugin.pytest_plugin_registered(pytest_plugin, m)
    assert m.blocked == {pytest_plugin.ENTRY_POINT}


def test_registered_by_the_entry_point_or_another_plugin_it_blocks_nothing():
    m = _Manager({"zeta_verify": pytest_plugin})
    pytest_plugin.pytest_plugin_registered(pytest_plugin, m)
    other = SimpleNamespace()
    m2 = _Manager({"other": other})
    pytest_plugin.pytest_plugin_registered(other, m2)
    assert m.blocked == set() == m2.blocked


def _entry_point_installed() -> bool:
    return pytest_plugin.plugin_installed()


@pytest.mark.full  # two pytest runs in subprocesses
@pytest.mark.parametrize("option", [["-p", "verify.pytest_plugin"], ["-p", "zeta_verify"], []])
def test_the_plugin_loads_by_either_name(tmp_path, option):
    if option == ["-p", "zeta_verify"] and not _entry_point_installed():
        pytest.skip("the package is not installed: no zeta_verify entry point")
    (tmp_path / "test_trivial.py").write_text("def test_one():\n    pass\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    cmd = [sys.executable, "-m", "pytest", *option, "--co", "-q", "-p", "no:cacheprovider", "--help"]
    run = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr[-2000:]
    if option or _entry_point_installed():
        assert "--zeta-hypothesis-profile" in run.stdout  # the plugin's option: it is loaded
    cmd = [sys.executable, "-m", "pytest", *option, "--co", "-q", "-p", "no:cacheprovider"]
    run = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, check=False)
    assert run.returncode == 0 and "1 test collected" in run.stdout, run.stdout[-2000:] + run.stderr[-2000:]
