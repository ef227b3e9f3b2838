"""Hardening: bad input is refused early, with one line naming the argument, the file or the limit."""

import pytest

from verify import cli
from verify.cases import parse_case
from zeta_theory.validation import check_int


def _main(capsys, *argv):
    rc = cli.main(list(argv))
    err = capsys.readouterr().err
    return rc, err


def _one_line_error(rc, err):
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("zeta-verify: error: "), err
    assert "Traceback" not in err
    return lines[0]


# -- 1. integer bounds --------------------------------------------------------------------------
@pytest.mark.parametrize("x", [1e308, 1e20, 2.0**60, -1e300])
def test_check_int_rejects_inexact_large_floats(x):
    with pytest.raises(ValueError, match="n="):
        check_int(x, "n")


def test_check_int_still_accepts_exact_floats_and_big_ints():
    assert check_int(3.0, "n") == 3
    assert check_int(2.0**53, "n") == 2**53
    assert check_int(10**30, "n") == 10**30


@pytest.mark.parametrize(
    ("table", "needle"),
    [
        ({"p": [0.5, 0.5], "k": 1, "n": [10**8]}, "n=100000000 must be <= 10000000"),
        ({"p": [0.5, 0.5], "k": 1, "n": [1e308]}, "n=1e+308"),
        ({"p": [0.5, 0.5], "k": 10**12, "n": [10]}, "k=1000000000000 must be <= "),
        ({"p": [0.5, 0.5], "k": 1, "n": list(range(2, 1100))}, "at most 1000"),
        ({"p": [1 / 1001] * 1001, "k": 1, "n": [10]}, "must be <= 1000"),
    ],
)
def test_case_sizes_are_bounded(table, needle):
    with pytest.raises(ValueError) as info:
        parse_case(table)
    assert needle in str(info.value)


def test_cli_rejects_huge_n_before_creating_anything(tmp_path, capsys):
    f = tmp_path / "c.toml"
    f.write_text("[[case]]\np = [0.5, 0.5]\nk = 1\nn = [1e12]\n")
    out = tmp_path / "out"
    rc, err = _main(capsys, "lemmas", "--cases", str(f), "--out", str(out))
    line = _one_line_error(rc, err)
    assert "n=" in line
    assert not out.exists()


# -- 2. empty --out / --dask --------------------------------------------------------------------
@pytest.mark.parametrize(
    "argv",
    [
        ["lemmas", "--out", ""],
        ["lemmas", "--dask", ""],
        ["experiments", "--out", ""],
        ["experiments", "--dask", ""],
        ["learner", "--out", ""],
    ],
)
def test_empty_out_or_dask_is_refused(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, err = _main(capsys, *argv)
    line = _one_line_error(rc, err)
    assert argv[1] in line and "must not be empty" in line
    assert list(tmp_path.iterdir()) == []


def test_ensure_out_dir_refuses_empty(tmp_path, monkeypatch):
    from verify.running.store import ensure_out_dir

    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match="out=''"):
        ensure_out_dir("")
