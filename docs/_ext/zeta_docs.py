"""Pages of the docs site that are generated from the code at build time, so they cannot drift.

* ``api/``: one page per public module (every module of ``zeta_theory`` and ``verify`` with an
  ``__all__``), documenting exactly the names of its ``__all__``. A name re-exported by a package
  (``zeta_theory.DirichletLearner``) is documented once, in the module that defines it, and the
  package's page links there.
* ``notebooks/``: the notebooks of ``notebooks/`` as stored, outputs included (myst-nb renders
  them; nothing is executed at build time: the test suite executes them).
* the ``zeta-verify-help`` directive: the ``--help`` text of a ``zeta-verify`` command, produced by
  the command's own argparse parser when the docs are built; ``zeta-verify-commands``: the list of
  subcommands (name and one-line help) from ``verify.cli.SUBCOMMANDS``; ``zeta-verify-other-commands``:
  a heading and the ``--help`` of every subcommand the page has no ``## zeta-verify NAME`` section
  for, so that a new subcommand is on the page the day it is added; ``zeta-notebooks``: the stored
  notebooks with their titles.

The generated folders are rewritten only when their content changes (Sphinx then rebuilds only
what changed) and are not under version control.
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
import io
import os
import pkgutil
import re
import shutil
from pathlib import Path

from docutils import nodes
from sphinx.util.docutils import SphinxDirective

PACKAGES = ("zeta_theory", "verify")
ROOT = Path(__file__).resolve().parents[2]


def public_modules() -> list[str]:
    """Every module of the packages that has an ``__all__``: the model (``zeta_theory``) first, then
    the laboratory (``verify``), each sorted by name."""
    names = []
    for top in PACKAGES:
        pkg = importlib.import_module(top)
        found = [top]
        for info in pkgutil.walk_packages(pkg.__path__, prefix=f"{top}."):
            if any(part.startswith("_") for part in info.name.split(".")):
                continue
            found.append(info.name)
        names += sorted(found)
    out = []
    for name in names:
        try:
            mod = importlib.import_module(name)
        except ImportError:  # an optional extra (gymnasium) missing: the module cannot be documented
            continue
        if hasattr(mod, "__all__"):
            out.append(name)
    return out


def _is_package(name: str) -> bool:
    return hasattr(importlib.import_module(name), "__path__")


def canonical_homes(modules: list[str]) -> dict[tuple[str, str], str]:
    """(module, name) -> the module whose page documents ``name``: where it is defined, or, for a
    constant, the first plain (non-package) module listing the same object under the same name.
    Objects are matched by name and identity (small ints and strings are shared objects in Python,
    so identity alone would tie unrelated constants). A name that is an alias of an object defined
    under another name (``verify.run_suite``) is documented where it is listed."""
    listed: dict[tuple[str, int], list[str]] = {}
    for mod in modules:
        m = importlib.import_module(mod)
        for name in m.__all__:
            listed.setdefault((name, id(getattr(m, name))), []).append(mod)
    homes = {}
    for mod in modules:
        m = importlib.import_module(mod)
        for name in m.__all__:
            obj = getattr(m, name)
            candidates = listed[(name, id(obj))]
            own = getattr(obj, "__module__", None) if (inspect.isclass(obj) or inspect.isroutine(obj)) else None
            if own in candidates:
                home = own
            elif own is not None and getattr(obj, "__name__", name) != name:
                home = mod
            else:
                plain = [c for c in candidates if not _is_package(c)]
                home = plain[0] if plain else candidates[0]
            homes[(mod, name)] = home
    return homes


def _directive(mod: str, name: str, obj) -> str:
    target = f"{mod}.{name}"
    if inspect.ismodule(obj):
        return f"- ``{name}``: the module :doc:`{obj.__name__}`\n"
    if inspect.isclass(obj):
        return f".. autoclass:: {target}\n   :members:\n   :show-inheritance:\n"
    if inspect.isroutine(obj):
        return f".. autofunction:: {target}\n"
    short = repr(obj)
    value = "" if len(short) <= 70 and "\n" not in short else "   :no-value:\n"
    return f".. autodata:: {target}\n{value}"


def api_pages(modules: list[str]) -> dict[str, str]:
    homes = canonical_homes(modules)
    pages = {}
    for mod in modules:
        m = importlib.import_module(mod)
        body = [f"# `{mod}`\n", "```{eval-rst}", f".. automodule:: {mod}\n   :no-members:\n", "```\n"]
        here = [n for n in m.__all__ if homes[(mod, n)] == mod]
        elsewhere = [n for n in m.__all__ if homes[(mod, n)] != mod]
        if elsewhere:
            body.append("Re-exported here, documented where they are defined:\n")
            body += [f"- {{py:obj}}`{n} <{homes[(mod, n)]}.{n}>`" for n in elsewhere]
            body.append("")
        if here:
            body.append("```{eval-rst}")
            body += [_directive(mod, n, getattr(m, n)) for n in here]
            body.append("```\n")
        pages[f"{mod}.md"] = "\n".join(body)
    toc = "\n".join(modules)
    pages["index.md"] = (
        "# API reference\n\n"
        "Every public name of `zeta_theory` (the model: numpy and scipy only) and `verify` (the\n"
        "laboratory), one page per module, generated from the modules' `__all__` and docstrings when\n"
        "the site is built.\n\n"
        f"```{{toctree}}\n:maxdepth: 1\n\n{toc}\n```\n"
    )
    return pages


def _write_if_changed(path: Path, text: str | bytes) -> None:
    data = text.encode() if isinstance(text, str) else text
    if not path.exists() or path.read_bytes() != data:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)


def _sync(folder: Path, files: dict[str, str | bytes]) -> None:
    for name, content in files.items():
        _write_if_changed(folder / name, content)
    if folder.exists():
        for old in folder.iterdir():
            if old.name not in files:
                old.unlink() if old.is_file() else shutil.rmtree(old)


def notebook_pages() -> dict[str, str | bytes]:
    books = sorted((ROOT / "notebooks").glob("*.ipynb"))
    pages: dict[str, str | bytes] = {nb.name: nb.read_bytes() for nb in books}
    toc = "\n".join(nb.stem for nb in books)
    pages["index.md"] = (
        "# Notebooks\n\n"
        "The notebooks of `notebooks/`, rendered with the outputs they were saved with (the site does\n"
        "not execute them; the test suite does, at a small budget: `tests/test_notebooks.py`).\n"
        "`notebooks/build_notebooks.py` writes them and `notebooks/run_notebooks.py` executes them.\n\n"
        f"```{{toctree}}\n:maxdepth: 1\n\n{toc}\n```\n"
    )
    return pages


def generate(app) -> None:
    src = Path(app.srcdir)
    _sync(src / "api", api_pages(public_modules()))
    _sync(src / "notebooks", notebook_pages())


def command_help(command: str) -> str:
    """The ``--help`` text of ``zeta-verify [command]``, as its parser prints it (100 columns)."""
    from verify.cli import main

    argv = [command, "--help"] if command else ["--help"]
    out = io.StringIO()
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "100"
    try:
        with contextlib.redirect_stdout(out):
            status = main(argv)
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old
    if status != 0:
        raise RuntimeError(f"zeta-verify {' '.join(argv)} exited with {status}")
    return out.getvalue().rstrip()


class ZetaVerifyHelp(SphinxDirective):
    """``zeta-verify-help`` [command]: a literal block with that command's ``--help``."""

    optional_arguments = 1

    def run(self):
        command = self.arguments[0] if self.arguments else ""
        text = command_help(command)
        block = nodes.literal_block(text, text)
        block["language"] = "text"
        return [block]


def subcommands() -> dict[str, str]:
    """name -> one-line help of every ``zeta-verify`` subcommand, from the command's own table."""
    from verify.cli import SUBCOMMANDS

    return {name: help_ for name, (_module, help_) in SUBCOMMANDS.items()}


class ZetaVerifyCommands(SphinxDirective):
    """``zeta-verify-commands``: a bullet list of the subcommands, ``name``: help."""

    def run(self):
        items = nodes.bullet_list()
        for name, help_ in subcommands().items():
            para = nodes.paragraph()
            para += nodes.literal(name, name)
            para += nodes.Text(f": {help_}")
            items += nodes.list_item("", para)
        return [items]


class ZetaVerifyOtherCommands(SphinxDirective):
    """``zeta-verify-other-commands``: for each subcommand without its own ``## zeta-verify NAME``
    section on this page, a heading (a rubric) and its ``--help``."""

    def run(self):
        source = Path(self.env.doc2path(self.env.docname)).read_text()
        described = set(re.findall(r"^#+ zeta-verify (\S+)\s*$", source, flags=re.M))
        out: list[nodes.Node] = []
        for name in subcommands():
            if name in described:
                continue
            out.append(nodes.rubric(f"zeta-verify {name}", f"zeta-verify {name}"))
            text = command_help(name)
            block = nodes.literal_block(text, text)
            block["language"] = "text"
            out.append(block)
        return out


def notebook_titles() -> dict[str, str]:
    """file name -> title (the first Markdown heading) of every stored notebook of ``notebooks/``."""
    import json

    titles = {}
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        cells = json.loads(nb.read_text())["cells"]
        text = next(("".join(c["source"]) for c in cells if c["cell_type"] == "markdown"), "")
        heading = next((line.lstrip("#").strip() for line in text.splitlines() if line.startswith("#")), nb.stem)
        titles[nb.name] = heading
    return titles


class ZetaNotebooks(SphinxDirective):
    """``zeta-notebooks``: a bullet list of the stored notebooks, file name and title, read from
    ``notebooks/`` when the site is built."""

    def run(self):
        items = nodes.bullet_list()
        for name, title in notebook_titles().items():
            para = nodes.paragraph()
            para += nodes.literal(name, name)
            para += nodes.Text(f": {title}")
            items += nodes.list_item("", para)
        return [items]


_LITERAL = re.compile(r"(``.*?``|`[^`]*`_?)")


def plain_bars(app, what, name, obj, options, lines) -> None:
    """Escape ``|`` outside inline literals and roles: the docstrings write ``|S|`` and
    ``|<zeta_hat>|`` for absolute values and sizes, never reST substitutions."""
    for i, line in enumerate(lines):
        if "|" in line:
            parts = _LITERAL.split(line)
            lines[i] = "".join(p if j % 2 else p.replace("|", "\\|") for j, p in enumerate(parts))


def no_type_docstring(app, what, name, obj, options, lines) -> None:
    """A constant without a ``#:`` comment gets no docstring (not the docstring of its type)."""
    own = type(obj).__doc__  # not always a string: a NamedTuple field's type holds a descriptor there
    if (
        what in ("data", "attribute")
        and isinstance(own, str)
        and own
        and "\n".join(lines).strip() == inspect.cleandoc(own).strip()
    ):
        lines.clear()


def attribute_prose(app, what, name, obj, options, lines) -> None:
    """Keep a constant's or attribute's first line as prose: napoleon reads ``type: text`` there,
    and the ``#:`` comments here say ``Names of ...: ...``. An empty comment line first is what
    napoleon takes instead (it renders as nothing)."""
    if what in ("data", "attribute", "property") and lines and ":" in lines[0]:
        lines[:0] = ["..", ""]


def setup(app):
    app.connect("builder-inited", generate)
    # before napoleon (priority 500), which rewrites the docstring
    app.connect("autodoc-process-docstring", no_type_docstring, priority=400)
    app.connect("autodoc-process-docstring", attribute_prose, priority=401)
    app.connect("autodoc-process-docstring", plain_bars)
    app.add_directive("zeta-verify-help", ZetaVerifyHelp)
    app.add_directive("zeta-verify-commands", ZetaVerifyCommands)
    app.add_directive("zeta-verify-other-commands", ZetaVerifyOtherCommands)
    app.add_directive("zeta-notebooks", ZetaNotebooks)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
