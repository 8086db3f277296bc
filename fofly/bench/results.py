"""The results file: JSON Lines, one record per finished run, safe against crashes.

Format (version 1)::

    {"format": "fofly-bench-results", "version": 1, "fofly": "0.2.0"}      <- header line
    {"algorithm": "foa", "hyper": {}, "problem": {"id": ..., "kwargs": {...}},
     "pop_size": 60, "max_iter": 1000, "seed": 3, "best_f": ..., "best_x": [...],
     "nfev": 60060, "nit": 1000, "optimum": 0.0, "wall_s": ..., "batch": 50,
     "curve": "<base64 of zlib of little-endian float64>"}                  <- one per run

* ``curve`` is the best-so-far after initialisation (index 0) and after every iteration
  (``nit + 1`` values), stored losslessly (float64 bytes, zlib, base64: about 3-10 kB per
  1001-point curve).  Floats elsewhere are JSON's shortest round-trip repr, also lossless.
* ``problem`` may hold ``"digests"`` (kwarg -> ``"sha256:<hex>"`` of the file the kwarg
  names, e.g. a URDF): the run is keyed by the file's content, not only its path.
* ``wall_s`` is the batched call's wall time divided by its number of runs (``batch``).
* Finished runs are appended with one ``write`` + ``fsync`` per batch, under an exclusive
  lock (one bench per file).  A kill mid-write can only leave a last line without its
  newline: reading ignores it and the next append cuts it off, so a rerun recomputes that
  run (nothing lost, nothing counted twice).  A last line that is a whole valid record
  (only its newline lost) is kept, and the next bench adds the newline.
* Every record is validated when read and before it is written: field types, values
  (``best_f`` not NaN, ``nfev >= 0``, ``0 <= nit <= max_iter <= MAX_ITER``, a non-empty
  finite ``best_x``), and the curve: exactly ``nit + 1`` values ending at ``best_f``, its
  decompression capped at that length.  Anything malformed (bad JSON, a missing field, a
  bad value, a foreign or newer file) raises :class:`ResultsError` naming the line, and the
  file is left untouched.  :func:`read_results` also checks each record against its
  problem and skips (with a warning on the ``fofly.bench`` logger) those that do not fit.
* The same run twice counts once; twice with different numbers, a warning names both.
* A new file is created and locked in one step (``O_CREAT``, ``flock``, then a check that
  the path still names the locked file), and gets its header under the lock: of two benches
  started at once on a new path, one holds the file and the other stops with
  :class:`ResultsError` before running anything.
"""

from __future__ import annotations

import base64
import json
import logging
import math
import os
import stat
import zlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from ..errors import FoflyError
from .grid import file_digests, run_key

try:  # POSIX advisory lock; without it (Windows) two benches on one file are not detected
    import fcntl
except ImportError:  # pragma: no cover - not on this platform
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "FORMAT",
    "MAX_ITER",
    "MAX_LINE",
    "VERSION",
    "ProblemCheck",
    "ResultsError",
    "ResultsFile",
    "RunRecord",
    "check_against_problems",
    "decode_curve",
    "encode_curve",
    "iter_records",
    "iter_results",
    "merge_records",
    "read_results",
]

FORMAT = "fofly-bench-results"
VERSION = 1
#: The most iterations a record may state (its curve holds ``nit + 1 <= MAX_ITER + 1`` values).
MAX_ITER = 10_000_000
#: The longest line a results file may hold (a record whose MAX_ITER-iteration curve does
#: not compress at all is about 107 MB).
MAX_LINE = 128 * 2**20

_log = logging.getLogger("fofly.bench")


class ResultsError(FoflyError, ValueError):
    """A results file that cannot be used (foreign, corrupt, newer, or in use)."""


def encode_curve(curve: Any) -> str:
    """float64 values -> base64 text of their zlib-compressed little-endian bytes."""
    raw = np.ascontiguousarray(curve, dtype="<f8").tobytes()
    return base64.b64encode(zlib.compress(raw, 6)).decode("ascii")


def decode_curve(text: str, max_values: int = MAX_ITER + 1) -> np.ndarray:
    """Inverse of :func:`encode_curve`; inflates at most ``max_values`` float64 values
    (``ValueError`` beyond: a small line cannot inflate into gigabytes)."""
    limit = 8 * max_values
    inflate = zlib.decompressobj()
    raw = inflate.decompress(base64.b64decode(text.encode("ascii"), validate=True), limit + 1)
    if len(raw) > limit or inflate.unconsumed_tail:
        raise ValueError(f"curve holds more than {max_values} values")
    if not inflate.eof:
        raise ValueError("curve data is truncated")
    if len(raw) % 8:
        raise ValueError("curve bytes are not a whole number of float64 values")
    return np.frombuffer(raw, dtype="<f8").astype(np.float64)


@dataclass
class RunRecord:
    """One finished run."""

    algorithm: str
    problem: dict[str, Any]
    pop_size: int
    max_iter: int
    seed: int
    best_f: float
    best_x: list[float]
    nfev: int
    nit: int
    curve: np.ndarray
    hyper: dict[str, Any] = field(default_factory=dict)
    optimum: float | None = None
    wall_s: float = 0.0
    batch: int = 1
    #: the run's budget of evaluations (``--max-evals``), or ``None`` (only ``max_iter``)
    max_evals: int | None = None
    #: where the record was read from (``"path:line"``), for messages; not stored
    source: str | None = field(default=None, compare=False, repr=False)

    @property
    def settings(self) -> dict[str, Any]:
        budget = {} if self.max_evals is None else {"max_evals": self.max_evals}
        return {"pop_size": self.pop_size, "max_iter": self.max_iter, **budget, "hyper": self.hyper}

    @property
    def key(self) -> str:
        """Identity of the run (algorithm, problem + kwargs, settings, seed)."""
        return run_key(self.algorithm, self.problem, self.settings, self.seed)

    def to_json(self) -> dict[str, Any]:
        return {
            "algorithm": self.algorithm,
            "hyper": self.hyper,
            "problem": self.problem,
            "pop_size": self.pop_size,
            "max_iter": self.max_iter,
            "seed": self.seed,
            "best_f": self.best_f,
            "best_x": self.best_x,
            "nfev": self.nfev,
            "nit": self.nit,
            "optimum": self.optimum,
            "wall_s": self.wall_s,
            "batch": self.batch,
            **({} if self.max_evals is None else {"max_evals": self.max_evals}),
            "curve": encode_curve(self.curve),
        }

    @property
    def numbers(self) -> tuple:
        """What the run computed (everything but its wall time, batch and source)."""
        return (
            self.best_f,
            tuple(self.best_x),
            self.nfev,
            self.nit,
            self.curve.tobytes(),
            self.optimum,
        )

    @classmethod
    def from_json(cls, d: Any) -> RunRecord:
        """Validate and convert one parsed line (``ValueError`` naming what is wrong)."""
        if not isinstance(d, dict):
            raise ValueError(f"a record must be a JSON object, got {type(d).__name__}")
        missing = [k for k in _FIELDS if k not in d]
        if missing:
            raise ValueError(f"record lacks field(s) {missing}")
        for k, types in _FIELDS.items():
            v = d[k]
            if not isinstance(v, types) or (isinstance(v, bool) and bool not in types):
                raise ValueError(f"field {k!r} has the wrong type ({type(v).__name__})")
        p = d["problem"]
        if not (isinstance(p.get("id"), str) and isinstance(p.get("kwargs"), dict)):
            raise ValueError("field 'problem' must be {'id': str, 'kwargs': {...}}")
        digests = p.get("digests", {})
        if not (
            isinstance(digests, dict)
            and all(isinstance(k, str) and isinstance(v, str) for k, v in digests.items())
        ):
            raise ValueError("field 'problem.digests' must map kwarg names to digest strings")
        problem = {"id": p["id"], "kwargs": p["kwargs"]}
        if digests:
            problem["digests"] = digests
        _check_values(d)
        try:
            curve = decode_curve(d["curve"], max_values=d["nit"] + 1)
        except (ValueError, zlib.error) as exc:
            raise ValueError(f"field 'curve' is not an encoded curve ({exc})") from None
        if len(curve) != d["nit"] + 1:
            raise ValueError(f"field 'curve' holds {len(curve)} values, expected nit + 1")
        if np.isnan(curve).any() or curve[-1] != d["best_f"]:
            raise ValueError("field 'curve' holds NaN or does not end at best_f")
        return cls(
            algorithm=d["algorithm"],
            problem=problem,
            pop_size=d["pop_size"],
            max_iter=d["max_iter"],
            seed=d["seed"],
            best_f=float(d["best_f"]),
            best_x=[float(v) for v in d["best_x"]],
            nfev=d["nfev"],
            nit=d["nit"],
            curve=curve,
            hyper=d["hyper"],
            optimum=None if d["optimum"] is None else float(d["optimum"]),
            wall_s=float(d["wall_s"]),
            batch=d["batch"],
            max_evals=d.get("max_evals"),
        )


def _check_values(d: dict[str, Any]) -> None:
    """The value rules of a record whose fields have the right types."""
    if not d["algorithm"]:
        raise ValueError("field 'algorithm' is empty")
    for k, low in (("pop_size", 1), ("max_iter", 1), ("seed", 0), ("nfev", 0), ("batch", 1)):
        if d[k] < low:
            raise ValueError(f"field {k!r} must be >= {low}, got {d[k]}")
    if d["max_iter"] > MAX_ITER:
        raise ValueError(f"field 'max_iter' must be <= {MAX_ITER}, got {d['max_iter']}")
    evals = d.get("max_evals")
    if evals is not None and (isinstance(evals, bool) or not isinstance(evals, int) or evals < 1):
        raise ValueError(f"field 'max_evals' must be an integer >= 1 or absent, got {evals!r}")
    if evals is not None and d["nfev"] > evals:
        raise ValueError(f"field 'nfev' = {d['nfev']} is over the run's max_evals = {evals}")
    if not 0 <= d["nit"] <= d["max_iter"]:
        raise ValueError(f"field 'nit' must be in 0 .. max_iter = {d['max_iter']}, got {d['nit']}")
    if math.isnan(d["best_f"]):
        raise ValueError("field 'best_f' is NaN")
    if not _finite_numbers(d["best_x"]):
        raise ValueError("field 'best_x' must be a non-empty list of finite numbers")
    if d["optimum"] is not None and not math.isfinite(d["optimum"]):
        raise ValueError("field 'optimum' must be finite or null")
    if not (math.isfinite(d["wall_s"]) and d["wall_s"] >= 0):
        raise ValueError(f"field 'wall_s' must be a finite time >= 0, got {d['wall_s']}")


def _finite_numbers(x: list[Any]) -> bool:
    """Whether ``x`` is a non-empty list of finite ints and floats (bools are not numbers).

    A finite sum of ints and floats has no NaN or infinity in it: one pass in C for the
    usual vector, the check value by value only when the sum is not finite (an overflow).
    """
    if not x:
        return False
    if set(map(type, x)) <= _NUM_TYPES:
        try:
            if math.isfinite(sum(x)):
                return True
        except OverflowError:  # a huge int
            pass
    return all(isinstance(v, _NUM) and not isinstance(v, bool) and math.isfinite(v) for v in x)


_NUM = (int, float)
_NUM_TYPES = {int, float}
_FIELDS: dict[str, tuple[type, ...]] = {
    "algorithm": (str,),
    "hyper": (dict,),
    "problem": (dict,),
    "pop_size": (int,),
    "max_iter": (int,),
    "seed": (int,),
    "best_f": _NUM,
    "best_x": (list,),
    "nfev": (int,),
    "nit": (int,),
    "optimum": (*_NUM, type(None)),
    "wall_s": _NUM,
    "batch": (int,),
    "curve": (str,),
}


def _header() -> bytes:
    from .. import __version__

    h = {"format": FORMAT, "version": VERSION, "fofly": __version__}
    return (json.dumps(h) + "\n").encode()


def _dumps(rec: RunRecord) -> bytes:
    return (json.dumps(rec.to_json(), separators=(",", ":")) + "\n").encode()


def _parse(path: Path, data: bytes) -> tuple[list[RunRecord], int]:
    """Records and the length of the valid prefix.

    The valid prefix ends at the last newline, or at the end of the data when the text
    after the last newline is a whole valid record (a write whose newline was lost): that
    record is kept.  Any other tail is a cut-off write, left out of the prefix.
    """
    end = data.rfind(b"\n") + 1
    if end == 0:
        raise ResultsError(
            f"{path} is not a fofly results file: no complete header line "
            f'(expected {{"format": "{FORMAT}", ...}})'
        )
    lines = data[:end].split(b"\n")[:-1]
    _check_header(path, lines[0])
    records = []
    for i, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        try:
            rec = RunRecord.from_json(json.loads(line))
        except (ValueError, TypeError, UnicodeDecodeError, RecursionError) as exc:
            raise ResultsError(f"{path} line {i} is corrupt: {exc}") from None
        rec.source = f"{path}:{i}"
        records.append(rec)
    tail = data[end:]
    if tail.strip():
        try:
            rec = RunRecord.from_json(json.loads(tail))
        except (ValueError, TypeError, UnicodeDecodeError, RecursionError):
            pass  # a write cut off by a kill: not a record
        else:
            rec.source = f"{path}:{len(lines) + 1}"
            records.append(rec)
            end = len(data)
    return records, end


def _open_results(path: Path) -> BinaryIO:
    """``path`` opened for reading if it is a regular file (a FIFO or a device is refused
    without blocking on it)."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise ResultsError(f"no results file at {path}") from None
    except OSError as exc:
        raise ResultsError(f"cannot read the results file {path}: {exc.strerror}") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        what = "a directory, not a results file" if stat.S_ISDIR(mode) else "not a regular file"
        raise ResultsError(f"{path} is {what}")
    return os.fdopen(fd, "rb")


def _check_header(path: Path, line: bytes) -> None:
    try:
        header = json.loads(line.decode("utf-8"))
    except (ValueError, UnicodeDecodeError, RecursionError):
        header = None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise ResultsError(
            f"{path} is not a fofly results file: its first line is not a "
            f'{{"format": "{FORMAT}", ...}} header'
        )
    if header.get("version") != VERSION:
        raise ResultsError(
            f"{path} is results format version {header.get('version')!r}; "
            f"this fofly reads version {VERSION}"
        )


def _record(path: Path, number: int, line: bytes) -> RunRecord:
    """One line, decoded as UTF-8, parsed and validated (``ResultsError`` naming it)."""
    try:
        text = line.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ResultsError(
            f"{path} line {number} is not UTF-8 text: byte 0x{line[exc.start]:02x} at "
            f"column {exc.start + 1}"
        ) from None
    try:
        rec = RunRecord.from_json(json.loads(text))
    except (ValueError, TypeError, RecursionError) as exc:
        raise ResultsError(f"{path} line {number} is corrupt: {exc}") from None
    rec.source = f"{path}:{number}"
    return rec


def iter_records(path: str | os.PathLike[str]) -> Iterator[RunRecord]:
    """The records of a results file, one at a time, read line by line (never the whole
    file at once), each validated as :func:`read_results` validates it.

    The file must be a regular file (a FIFO or a device is refused without blocking);
    lines are UTF-8, at most :data:`MAX_LINE` bytes; a bad line raises
    :class:`ResultsError` naming the file and the line.  A last line without its newline
    is kept when it is a whole valid record, else ignored (a write cut off by a kill).
    """
    path = Path(path)
    with _open_results(path) as fh:
        first = fh.readline(MAX_LINE + 1)
        if not first.endswith(b"\n"):
            raise ResultsError(
                f"{path} is not a fofly results file: no complete header line "
                f'(expected {{"format": "{FORMAT}", ...}})'
            )
        _check_header(path, first)
        number = 1
        while line := fh.readline(MAX_LINE + 1):
            number += 1
            if len(line) > MAX_LINE:
                raise ResultsError(
                    f"{path} line {number} is corrupt: longer than {MAX_LINE:,} bytes"
                )
            if not line.endswith(b"\n"):  # the last line lost its newline
                try:
                    rec = _record(path, number, line) if line.strip() else None
                except ResultsError:
                    rec = None  # a write cut off by a kill: not a record
                if rec is not None:
                    yield rec
                return
            if line.strip():
                yield _record(path, number, line)


def iter_results(
    path: str | os.PathLike[str], *, check_problems: bool = True
) -> Iterator[RunRecord]:
    """:func:`iter_records`, with each record checked against its problem as
    :func:`read_results` checks it (records that do not fit are skipped; the warnings come
    when the file is read to its end).  Runs found twice are not merged here: see
    :func:`merge_records` or :class:`fofly.bench.tally.Tally`."""
    checker = ProblemCheck() if check_problems else None
    for rec in iter_records(path):
        if checker is None or checker.fits(rec):
            yield rec
    if checker is not None:
        checker.warn()


def read_results(path: str | os.PathLike[str], *, check_problems: bool = True) -> list[RunRecord]:
    """Every valid record of a results file (a cut-off last write is ignored).

    Every record is validated (types, values, the curve's length ``nit + 1``, decompression
    capped): a bad one raises :class:`ResultsError` naming its line.  With
    ``check_problems``, each record is also checked against its problem (made once per
    problem): records whose problem cannot be made (e.g. a missing URDF or an uninstalled
    plugin), whose file changed since (``problem["digests"]``), or whose ``best_x`` does not
    fit the problem's dimension are skipped, each with a warning on the ``fofly.bench``
    logger.  The same run twice counts once; twice with different numbers, a warning names
    both lines and the first is kept.  The file is read line by line (:func:`iter_records`);
    the records, with their curves, are all held: a report streams them instead
    (:class:`fofly.bench.tally.Tally`).
    """
    records = merge_records(iter_records(path))
    return check_against_problems(records) if check_problems else records


def merge_records(records: Iterable[RunRecord]) -> list[RunRecord]:
    """The records with each run (key) once, the first kept; a warning for every run found
    again with different numbers (a tampered file, or files from different machines)."""
    seen: dict[str, RunRecord] = {}
    for r in records:
        first = seen.setdefault(r.key, r)
        if first is not r and first.numbers != r.numbers:
            _log.warning(
                "%s and %s hold the same run (%s seed %d on %s) with different results; "
                "keeping the first",
                first.source or "a record",
                r.source or "another",
                r.algorithm,
                r.seed,
                r.problem["id"],
            )
    return list(seen.values())


def check_against_problems(records: Iterable[RunRecord]) -> list[RunRecord]:
    """The records that fit their problem (see :func:`read_results`); a warning for each
    group skipped."""
    checker = ProblemCheck()
    kept = [r for r in records if checker.fits(r)]
    checker.warn()
    return kept


class ProblemCheck:
    """Checks records against their problems (each problem made once), one at a time;
    :meth:`warn` logs one warning per group skipped (see :func:`read_results`)."""

    def __init__(self) -> None:
        self._made: dict[str, tuple[Any, str | None]] = {}
        self._skipped: dict[tuple[str, str], list[str]] = {}
        self._counts: dict[tuple[str, str], int] = {}

    def fits(self, r: RunRecord) -> bool:
        """Whether ``r`` fits its problem (remembered for :meth:`warn` when not)."""
        from .grid import ProblemSpec

        pkey = json.dumps(r.problem, sort_keys=True)
        if pkey not in self._made:
            spec = ProblemSpec(r.problem["id"], r.problem["kwargs"])
            why = None
            if file_digests(spec.kwargs) != r.problem.get("digests", {}):
                why = "a file it names has changed (or gone) since the run"
            try:
                problem = None if why else spec.make()
            except Exception as exc:  # anything a problem's constructor may raise
                problem, why = None, f"the problem cannot be made ({type(exc).__name__}: {exc})"
            self._made[pkey] = (getattr(problem, "dim", None), why)
        dim, why = self._made[pkey]
        if why is None and dim is not None and len(r.best_x) != dim:
            why = f"best_x has {len(r.best_x)} values, the problem's dimension is {dim}"
        if why is None:
            return True
        group = (r.problem["id"], why)
        where = self._skipped.setdefault(group, [])
        if len(where) < 3:  # the first three are named
            where.append(r.source or "?")
        self._counts[group] = self._counts.get(group, 0) + 1
        return False

    def warn(self) -> None:
        """One warning per (problem, reason) skipped since the last call."""
        for (pid, why), where in self._skipped.items():
            n = self._counts[pid, why]
            text = ", ".join(where) + (", ..." if n > 3 else "")
            _log.warning("skipped %d record(s) of %s (%s): %s", n, pid, text, why)
        self._skipped.clear()
        self._counts.clear()


class ResultsFile:
    """A results file opened for a bench: locked, repaired, appended to run by run.

    Use as a context manager::

        with ResultsFile(path) as rf:
            done = rf.keys          # keys of the finished runs
            rf.append(records)      # one write + fsync
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._fd: int | None = None
        self.records: list[RunRecord] = []
        self.keys: set[str] = set()
        self.repaired = 0  # bytes of a truncated last line cut off on opening

    def __enter__(self) -> ResultsFile:
        self.open()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def open(self) -> None:
        """Create or validate the file, lock it, cut off a truncated tail.

        Creating and locking are one step: the file is opened with ``O_CREAT`` (never
        replaced), locked, and the lock kept only if the path still names the locked file;
        a new (empty) file gets its header under the lock.
        """
        if self.path.is_dir():
            raise ResultsError(f"{self.path} is a directory, not a results file")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ResultsError(f"cannot create the folder of {self.path}: {exc}") from None
        fd = self._open_locked()
        try:
            data = _read_all(fd)
            if not data.endswith(b"\n") and _header().startswith(data):
                # new, or a creation cut off before its header was whole: write the header
                os.ftruncate(fd, 0)
                _write_all(fd, _header())
                os.fsync(fd)
                data = _header()
            records, end = _parse(self.path, data)  # raises before anything is changed
            if end < len(data):  # a write cut off by a kill: cut it off
                os.ftruncate(fd, end)
                os.fsync(fd)
                self.repaired = len(data) - end
            elif not data.endswith(b"\n"):  # a whole last record lost its newline: keep it
                _write_all(fd, b"\n")
                os.fsync(fd)
        except OSError as exc:
            os.close(fd)
            raise ResultsError(f"cannot write the results file {self.path}: {exc}") from None
        except BaseException:
            os.close(fd)
            raise
        self._fd = fd
        self.records = merge_records(records)
        self.keys = {r.key for r in self.records}

    def _open_locked(self) -> int:
        """A descriptor of the file at ``self.path`` (created if absent), exclusively locked."""
        for _ in range(100):
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o666)
            except OSError as exc:
                raise ResultsError(f"cannot open the results file {self.path}: {exc}") from None
            try:
                if fcntl is not None:
                    try:
                        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    except BlockingIOError:
                        raise ResultsError(
                            f"{self.path} is in use by another fofly bench (locked)"
                        ) from None
                held = os.fstat(fd)
                try:
                    now = os.stat(self.path)
                except FileNotFoundError:
                    now = None
            except BaseException:
                os.close(fd)
                raise
            if not stat.S_ISREG(held.st_mode):  # e.g. /dev/full, a FIFO: never read those
                os.close(fd)
                raise ResultsError(f"{self.path} is not a regular file")
            if now is not None and (now.st_ino, now.st_dev) == (held.st_ino, held.st_dev):
                return fd
            os.close(fd)  # the path was replaced or removed after we opened it: again
        raise ResultsError(f"{self.path} keeps being replaced while it is opened")

    def append(self, records: Iterable[RunRecord]) -> int:
        """Append the runs not already in the file; one write + fsync. Returns how many."""
        if self._fd is None:
            raise RuntimeError("ResultsFile is not open")
        new = []
        for r in records:
            if r.key not in self.keys:
                self.keys.add(r.key)
                new.append(r)
        if not new:
            return 0
        good, lines, bad = [], [], None
        for r in new:  # never write what could not be read back
            line = _dumps(r)
            try:
                RunRecord.from_json(json.loads(line))
            except (ValueError, TypeError) as exc:
                self.keys.discard(r.key)
                bad = bad or (r, exc)
                continue
            good.append(r)
            lines.append(line)
        if lines:
            try:
                _write_all(self._fd, b"".join(lines))
                os.fsync(self._fd)
            except OSError as exc:  # e.g. the disk is full: a cut-off line is cut off later
                self.keys.difference_update(r.key for r in good)
                raise ResultsError(
                    f"cannot append to the results file {self.path}: {exc}; the runs "
                    "written before are kept, rerun to continue"
                ) from None
            self.records += good
        if bad is not None:
            r, why = bad
            raise ResultsError(
                f"run {r.algorithm} seed {r.seed} on {r.problem['id']} cannot be stored "
                f"in {self.path}: {why}"
            )
        return len(good)

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # releases the lock
            self._fd = None


def _read_all(fd: int) -> bytes:
    os.lseek(fd, 0, os.SEEK_SET)
    chunks = []
    while chunk := os.read(fd, 1 << 20):
        chunks.append(chunk)
    return b"".join(chunks)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]
