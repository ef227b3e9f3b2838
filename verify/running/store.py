"""Atomic, crash-safe output files and the task store shared by every ``zeta-verify`` subcommand.

A result file is either absent or complete: each writer writes a temporary file in the same
folder, flushes it to disk and renames it over the target (``os.replace`` is atomic on POSIX and
Windows). An interrupted run therefore never leaves a half-written file behind.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import importlib.metadata
import io
import json
import math
import os
import platform
import stat
import sys
import tempfile
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import scipy

from verify.reporting.text import csv_cell
from verify.running.execution import run_tasks
from verify.running.progress import progress_bar
from zeta_theory import __version__

__all__ = [
    "MAX_TASK_FILE_BYTES",
    "STORE_FORMAT",
    "OutDirInUse",
    "TaskStore",
    "TasksInterrupted",
    "UnsafeOutput",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "check_output_path",
    "ensure_out_dir",
    "from_jsonable",
    "holding_out_locks",
    "payload_checksum",
    "read_input_file",
    "report_rejected",
    "run_meta",
    "run_stored",
    "task_file_name",
    "to_jsonable",
    "versions",
    "write_csv",
]


def _umask() -> int:
    """The process umask (read by setting it and putting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class UnsafeOutput(ValueError):
    """An output path that is a symbolic link, a directory, a FIFO or a device, or that cannot be
    written: refused (one line naming it; exit status 2 on the command line)."""


def check_output_path(path: str | os.PathLike) -> Path:
    """``path`` as a Path when a file may be written there: absent or a regular file, and not a
    symbolic link (a link is never written through, nor replaced); :class:`UnsafeOutput` naming it
    otherwise."""
    path = Path(path)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return path
    except OSError as exc:
        raise UnsafeOutput(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    if stat.S_ISLNK(st.st_mode):
        raise UnsafeOutput(
            f"refusing to write {str(path)!r}: it is a symbolic link (remove it or choose another --out)"
        )
    if not stat.S_ISREG(st.st_mode):
        raise UnsafeOutput(f"refusing to write {str(path)!r}: it is not a regular file (a directory, FIFO or device)")
    return path


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, created without
    following links, + ``os.replace``); a ``path`` that is a link or not a regular file, or a
    folder that cannot be written, is refused with :class:`UnsafeOutput` naming ``path``."""
    path = check_output_path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise UnsafeOutput(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            # mkstemp creates the file 0600; give it the mode open() would (0666 less the umask)
            os.fchmod(fh.fileno(), 0o666 & ~_umask())
            os.fsync(fh.fileno())
        check_output_path(path)  # not made a link while it was written
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError):
            raise UnsafeOutput(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples, dataclass-like mappings and non-finite floats to JSON.

    Non-finite floats become the strings ``"inf"``, ``"-inf"`` and ``"nan"`` so that the file is
    strict JSON (``json.loads`` of standard parsers) and an infinite value is never silently lost.
    """
    t = type(obj)
    if t is float:
        return obj if math.isfinite(obj) else ("nan" if math.isnan(obj) else ("inf" if obj > 0 else "-inf"))
    if t is int or t is str or t is bool or obj is None:
        return obj
    if t is list and all(type(v) is float and math.isfinite(v) for v in obj):
        return obj  # a list of finite floats is JSON already (the common case: curves)
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "biu" or (obj.dtype.kind == "f" and np.isfinite(obj).all()):
            return obj.tolist()  # already JSON values (the same as element by element, faster)
        return [to_jsonable(v) for v in obj.tolist()]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return x
    if hasattr(obj, "__dataclass_fields__"):
        return {f: to_jsonable(getattr(obj, f)) for f in obj.__dataclass_fields__}
    if isinstance(obj, Path):
        return str(obj)
    return obj


def from_jsonable(obj: Any) -> Any:
    """Undo :func:`to_jsonable`'s strings for non-finite floats (``"inf"``, ``"-inf"``, ``"nan"``)."""
    if isinstance(obj, dict):
        return {k: from_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [from_jsonable(v) for v in obj]
    if obj in ("inf", "-inf", "nan"):
        return float(obj)
    return obj


def atomic_write_json(path: str | os.PathLike, obj: Any, *, indent: int | None = 2) -> Path:
    """Write ``obj`` as strict JSON atomically (see :func:`to_jsonable`), indented by ``indent``
    (None: compact, one line, written by the json module's C encoder: several times faster for
    large arrays)."""
    return atomic_write_text(path, json.dumps(to_jsonable(obj), indent=indent, allow_nan=False) + "\n")


def write_csv(
    path: str | os.PathLike, rows: Iterable[Mapping[str, Any]], fieldnames: Sequence[str] | None = None
) -> Path:
    """Write a tidy table (one mapping per row) as CSV, atomically; strings go through
    :func:`verify.reporting.text.csv_cell` (no formula, no control character)."""
    rows = list(rows)
    given = fieldnames is not None
    fields = list(fieldnames) if fieldnames is not None else list(dict.fromkeys(k for r in rows for k in r))
    if given:
        for r in rows:
            extra = r.keys() - set(fields)
            if extra:  # as csv.DictWriter refuses them
                raise ValueError(f"dict contains fields not in fieldnames: {', '.join(map(repr, sorted(extra)))}")
    cells: dict[str, Any] = {}  # a table repeats its strings (names, labels): each made safe once

    def cell(v: Any) -> Any:
        t = type(v)
        if t is str:
            c = cells.get(v)
            if c is None:
                c = cells[v] = csv_cell(v)
            return c
        return v if t is int or (t is float and math.isfinite(v)) else to_jsonable(v)

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(fields)
    w.writerows([cell(r.get(k, "")) for k in fields] for r in rows)
    return atomic_write_text(path, buf.getvalue())


def ensure_out_dir(out: str | os.PathLike, name: str = "out", *, lock: bool = False) -> Path:
    """Create ``out`` (and parents) and check it is writable; ValueError naming it otherwise (and
    the folders it created removed again).

    ``lock``: also take an exclusive lock on ``out/.lock`` (``fcntl.flock``), held until the
    function decorated with :func:`holding_out_locks` that called this returns (or the process
    ends, SIGKILL included), so that two runs cannot write the same folder at once; a second run
    gets :class:`OutDirInUse` (a ValueError: one line and exit status 2) naming the folder and the
    process that holds it."""
    if not str(out).strip():
        raise ValueError(f"{name}={str(out)!r} must not be empty (name a directory)")
    path = Path(out)
    created = [p for p in (path, *path.parents) if not p.exists()]
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".write-probe.", delete=True):
            pass
    except OSError as exc:
        for p in created:  # deepest first; only folders this call made, and only if still empty
            try:
                p.rmdir()
            except OSError:
                pass
        raise ValueError(f"{name}={str(out)!r} is not a writable directory ({exc.strerror or exc})") from None
    if lock:
        _lock_out_dir(path, name)
    return path


def versions() -> dict[str, str]:
    """Versions of Python, the platform and the scientific stack, for ``results.json`` meta."""
    return {
        "zeta_theory": __version__,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "statsmodels": importlib.metadata.version("statsmodels"),  # its metadata: importing it costs 0.3 s
    }


# ----------------------------------------------------------------------------- the task store
#: Format of a saved task file; a file of another format is recomputed, never read. Format 3 adds
#: the ``checksum`` of the payload (files of format 2 have none and are recomputed).
STORE_FORMAT = 3


def _package_version() -> str:

    return __version__


#: Largest saved task file :meth:`TaskStore.load` reads, in bytes.
MAX_TASK_FILE_BYTES = 512 * 1024 * 1024


def read_input_file(path: str | os.PathLike, what: str, *, max_bytes: int) -> bytes:
    """The bytes of ``path``, read only when it is a regular file (not a symbolic link, FIFO,
    device or directory) of at most ``max_bytes`` bytes: opened without following links and
    without blocking, checked on the open file, then read. FileNotFoundError when it is absent;
    ValueError naming ``what`` and the path otherwise (never a hang, never an unbounded read)."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise
    except OSError as exc:
        kind = "a symbolic link" if os.path.islink(path) else (exc.strerror or str(exc))
        raise ValueError(f"{what} {str(path)!r} cannot be read: {kind}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(f"{what} {str(path)!r} is not a regular file (a directory, FIFO or device); remove it")
        if st.st_size > max_bytes:
            raise ValueError(f"{what} {str(path)!r} is {st.st_size} bytes; at most {max_bytes} bytes are read")
        chunks, total = [], 0
        while True:
            chunk = os.read(fd, 1 << 20)
            if not chunk:
                break
            total += len(chunk)
            if total > max_bytes:  # grew while it was read
                raise ValueError(f"{what} {str(path)!r} is larger than {max_bytes} bytes")
            chunks.append(chunk)
    except OSError as exc:
        raise ValueError(f"{what} {str(path)!r} cannot be read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    return b"".join(chunks)


def task_file_name(key: Any) -> str:
    """The file name of a task key: a string key as it is, a tuple's parts joined by ``-`` with
    dots as ``p``; any character other than letters, digits and ``-_+.`` becomes ``_``."""
    name = key if isinstance(key, str) else "-".join(str(k) for k in key).replace(".", "p")
    safe = "".join(ch if ch.isalnum() or ch in "-_+." else "_" for ch in name)
    return f"{safe}.json"


def payload_checksum(payload: Mapping[str, Any]) -> str:
    """``"sha256:<hex>"`` of the canonical JSON of ``payload`` (keys sorted, no spaces, ASCII): what
    a task file's ``checksum`` holds for its ``format``, ``zeta_theory``, ``kind``, ``settings`` and
    ``result``."""
    return _checksum_of_json(to_jsonable(payload))


def _checksum_of_json(payload: Any) -> str:
    """:func:`payload_checksum` of a ``payload`` that is JSON values already (``to_jsonable``'s output)."""
    return _checksum_of_text(_canonical_json(payload))


def _canonical_json(payload: Any) -> str:
    """The canonical JSON text a checksum is of: keys sorted, no spaces, ASCII."""
    return json.dumps(payload, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def _checksum_of_text(text: str) -> str:
    return "sha256:" + hashlib.sha256(text.encode("ascii")).hexdigest()


_PAYLOAD_KEYS = ("format", "zeta_theory", "kind", "settings", "result")


class TaskStore:
    """The saved results of one kind of task (a case, an (experiment, agent) pair, a Lemma 4
    sweep point) in one folder, one JSON file per task.

    A file holds ``{"format", "zeta_theory", "kind", "settings", "result", "checksum"}``, the
    checksum being :func:`payload_checksum` of the other five. It is written atomically as the
    task finishes, so an interrupted run keeps every finished task, and :meth:`load` returns its
    result only when the file is of this store format, this package version and this kind, was
    computed with exactly ``settings`` (compared as JSON), its checksum matches its contents and
    the caller's ``decode`` (the schema check of the result) accepts it. A file that is missing, of
    other settings, unreadable, damaged, edited or of a wrong structure is recomputed, never
    trusted and never a crash; the files rejected for a reason other than their settings are
    listed in :attr:`rejected` (path, reason) so that the run can say which it recomputes.
    """

    #: Largest task file read, in bytes (a larger one is refused, naming it, never read).
    max_bytes = MAX_TASK_FILE_BYTES

    def __init__(self, folder: str | os.PathLike, kind: str) -> None:
        self.folder = Path(folder)
        self.kind = kind
        self.rejected: list[tuple[Path, str]] = []

    def path(self, key: Any) -> Path:
        return self.folder / task_file_name(key)

    def load(self, key: Any, settings: Mapping[str, Any], decode=None) -> Any | None:
        """The saved result of ``key`` computed with ``settings``, or None (see the class).

        ``decode(result)`` checks the result's structure and may turn the JSON result into the
        caller's object; a ``None`` return or any ``Exception`` from it rejects the file."""
        path = self.path(key)
        try:
            data = read_input_file(path, f"saved task file of {self.kind!r}", max_bytes=self.max_bytes)
        except FileNotFoundError:
            return None
        try:
            doc = json.loads(data.decode("utf-8"))
        except (ValueError, RecursionError) as exc:
            return self._reject(path, f"unreadable ({type(exc).__name__})")
        if not isinstance(doc, dict) or not all(k in doc for k in _PAYLOAD_KEYS):
            return self._reject(path, "not a task file (missing fields)")
        if doc["format"] != STORE_FORMAT:
            return self._reject(path, f"saved in format {_short(doc['format'])}, not {STORE_FORMAT}")
        if doc["zeta_theory"] != _package_version():
            return self._reject(path, f"saved by zeta_theory {_short(doc['zeta_theory'])}")
        if doc["kind"] != self.kind or doc["settings"] != to_jsonable(settings):
            return None  # another task's or another run's file: recomputed (and replaced)
        try:
            good = doc.get("checksum") == payload_checksum({k: doc[k] for k in _PAYLOAD_KEYS})
        except (TypeError, ValueError):
            good = False
        if not good:
            return self._reject(path, "checksum mismatch (its contents were changed after it was written)")
        if decode is None:
            return doc["result"]
        try:
            out = decode(doc["result"])
        except Exception as exc:  # a wrong structure: KeyError, AttributeError, IndexError, ...
            return self._reject(path, f"wrong structure ({type(exc).__name__}: {_short(exc)})")
        if out is None:
            return self._reject(path, "wrong structure")
        return out

    def _reject(self, path: Path, reason: str) -> Any:
        self.rejected.append((path, reason))
        return None

    def save(self, key: Any, settings: Mapping[str, Any], result: Any) -> Path:
        self.folder.mkdir(parents=True, exist_ok=True)
        doc = {
            "format": STORE_FORMAT,
            "zeta_theory": _package_version(),
            "kind": self.kind,
            "settings": to_jsonable(settings),
            "result": to_jsonable(result),
        }
        # the file is the checksum's own canonical text (the doc is JSON values already: converted
        # and encoded once) with the checksum added as its last field
        text = _canonical_json(doc)
        return atomic_write_text(self.path(key), f'{text[:-1]},"checksum":"{_checksum_of_text(text)}"}}\n')


def _short(x: Any, limit: int = 80) -> str:
    text = " ".join(str(x).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def report_rejected(stores: Iterable[TaskStore], file=None, limit: int = 10) -> int:
    """Print one line per saved file a resume did not trust (``resume: recomputing PATH: REASON``,
    at most ``limit``, then a count) on ``file`` (stderr); clears the lists; returns the number."""
    rejected = [r for s in stores for r in s.rejected]
    for s in stores:
        s.rejected = []
    file = sys.stderr if file is None else file
    for path, reason in rejected[:limit]:
        print(f"resume: recomputing {path}: {reason}", file=file)
    if len(rejected) > limit:
        print(f"resume: recomputing {len(rejected) - limit} more saved files that failed validation", file=file)
    return len(rejected)


class TasksInterrupted(KeyboardInterrupt):
    """An interrupt (Ctrl-C, SIGTERM) during :func:`run_stored`: ``kept`` tasks of ``total`` are
    saved under ``folder``; ``str()`` says so in one line."""

    def __init__(self, kept: int, total: int, folder: Path) -> None:
        super().__init__(kept, total, folder)
        self.kept, self.total, self.folder = kept, total, folder

    def __str__(self) -> str:
        return f"{self.kept} of {self.total} tasks finished and are saved under {self.folder}"


def run_stored(
    fn,
    tasks: Sequence[tuple[Any, tuple]],
    store: TaskStore,
    settings: Mapping[Any, Mapping[str, Any]],
    ex,
    *,
    resume: bool = False,
    decode=None,
    on_done=None,
    desc: str | None = None,
    unit: str = "task",
) -> tuple[dict[Any, Any], int]:
    """The one pipeline of every command: run ``fn(*args)`` for each ``(key, args)`` of ``tasks``
    on the executor ``ex``, reusing with ``resume`` each result that ``store`` holds for
    ``settings[key]`` and saving every new one as it finishes.

    Returns ``(results by key, number of tasks resumed)``; results keep the order of ``tasks``.
    New results are returned as ``fn`` gave them (``decode`` is applied to saved ones only: it is
    their schema check). A saved file that fails validation is recomputed and said on stderr
    (:func:`report_rejected`). ``on_done(key)`` is called after each task is saved or resumed (a
    progress bar). An interrupt raises :class:`TasksInterrupted` (a KeyboardInterrupt) after
    every finished task was saved. ``desc``: draw
    a progress bar of that name over the tasks (:mod:`verify.running.progress`; resumed tasks count
    as done).
    """

    if desc is not None:
        bar = progress_bar(len(tasks), desc, unit)
        user_done = on_done

        def on_done(key: Any) -> None:
            bar.update(1)
            if user_done is not None:
                user_done(key)

        try:
            return run_stored(fn, tasks, store, settings, ex, resume=resume, decode=decode, on_done=on_done)
        finally:
            bar.close()

    found: dict[Any, Any] = {}
    todo = []
    for key, args in tasks:
        r = store.load(key, settings[key], decode) if resume else None
        if r is None:
            todo.append((key, args))
        else:
            found[key] = r
            if on_done is not None:
                on_done(key)
    report_rejected([store])
    n_resumed = len(found)
    try:
        for key, r in run_tasks(fn, todo, ex):
            store.save(key, settings[key], r)
            found[key] = r
            if on_done is not None:
                on_done(key)
    except TasksInterrupted:
        raise
    except KeyboardInterrupt:
        raise TasksInterrupted(len(found), len(tasks), store.folder) from None
    return {key: found[key] for key, _ in tasks}, n_resumed


# ----------------------------------------------------------------------------- the lock on --out
class OutDirInUse(ValueError):
    """Another run holds the lock on the output folder (exit status 2 on the command line)."""


_HELD: list[tuple[str, Any]] = []  # (resolved folder, open lock file), in the order taken


def _lock_out_dir(path: Path, name: str) -> None:
    """Take the exclusive lock on ``path/.lock`` (``fcntl.flock``) unless this process holds it."""
    key = str(path.resolve())
    if any(k == key for k, _ in _HELD):
        return
    try:
        import fcntl  # lazy: POSIX only
    except ImportError:  # pragma: no cover - not POSIX: nothing is locked
        return
    fh = _open_lock_file(path / ".lock", name)
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.seek(0)
        holder = " ".join(fh.read().split())[:40] or "another process"
        fh.close()
        raise OutDirInUse(
            f"{name}={str(path)!r} is in use by another run ({holder} holds {path / '.lock'}); "
            "wait for it to finish or choose another folder"
        ) from None
    fh.seek(0)
    fh.truncate()
    fh.write(f"pid {os.getpid()}\n")
    fh.flush()
    _HELD.append((key, fh))


def _open_lock_file(lock: Path, name: str):
    """``lock`` opened for reading and writing, created if absent, never through a symbolic link
    and only when it is a regular file (a FIFO would block, a link would be written through);
    :class:`UnsafeOutput` naming it otherwise."""
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(lock, flags, 0o666)
    except OSError as exc:
        why = "it is a symbolic link" if os.path.islink(lock) else (exc.strerror or str(exc))
        raise UnsafeOutput(f"{name}: cannot use the lock file {str(lock)!r}: {why}") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise UnsafeOutput(f"{name}: the lock file {str(lock)!r} is not a regular file (a FIFO, device or directory)")
    return os.fdopen(fd, "r+")


def holding_out_locks(fn):
    """Decorator of a run (``runner.run``, a command's ``run``): the locks its
    ``ensure_out_dir(..., lock=True)`` calls take are held until it returns or raises."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        mark = len(_HELD)
        try:
            return fn(*args, **kwargs)
        finally:
            while len(_HELD) > mark:
                _key, fh = _HELD.pop()
                fh.close()  # closing the file releases its flock

    return wrapper


def run_meta(
    *, seed: int | None, started: float, command: str | None, workers: int | None = None, dask: str | None = None
) -> dict[str, Any]:
    """The meta block every command's results.json opens with: versions, root seed, the command
    line, the start time (UTC) and the executor. The caller adds its own fields and, last,
    ``wall_time_s``."""

    return {
        "versions": versions(),
        "seed": seed,
        "command": command,
        "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
        "executor": {"workers": workers, "dask": dask},
    }
