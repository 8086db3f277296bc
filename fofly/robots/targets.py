"""Desired end poses: the check shared by :func:`fofly.ik.solve` and the IK env, poses from a
position and an orientation, and target files.

:func:`read_targets` reads JSON text or a ``.json`` / ``.npy`` file holding one 4x4 or a stack
``(K, 4, 4)``, ``(K, 7)`` rows ``x y z qw qx qy qz`` or ``(K, 6)`` rows ``x y z roll pitch
yaw``, or a ``.csv`` with a header naming the columns ``x,y,z,qw,qx,qy,qz`` or
``x,y,z,roll,pitch,yaw`` (any order).  :func:`pose_from_xyz` builds poses from positions and a
unit quaternion (scalar first, normalised) or URDF roll-pitch-yaw (``R = Rz(Y) Ry(P) Rx(R)``).
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import os
import re
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

from .._io import open_regular, read_text
from ..errors import ArgumentTypeError, ArgumentValueError, InputFileError

__all__ = [
    "MAX_JSON_BYTES",
    "MAX_JSON_DEPTH",
    "MAX_LINE_CHARS",
    "MAX_NUMBER_CHARS",
    "MAX_TARGET_BYTES",
    "ORTHONORMAL_TOL",
    "check_target",
    "pose_from_xyz",
    "read_targets",
]

_QUAT_COLUMNS = ("x", "y", "z", "qw", "qx", "qy", "qz")
_RPY_COLUMNS = ("x", "y", "z", "roll", "pitch", "yaw")

#: Tolerance on ``|R^T R - I|`` and ``|det R - 1|`` when a target is checked (the paper's
#: eq. 25 is printed to 10 decimals).
ORTHONORMAL_TOL = 1e-6

#: The largest target file :func:`read_targets` reads (a ``.csv`` or ``.npy``; 256 MiB).
MAX_TARGET_BYTES = 256 * 2**20
#: The largest JSON target document (64 MiB: parsed JSON takes several times its size).
MAX_JSON_BYTES = 64 * 2**20
#: The deepest nesting of a JSON target document (a ``(K, 4, 4)`` stack needs 3).
MAX_JSON_DEPTH = 16
#: The longest number accepted in a target file, in characters.
MAX_NUMBER_CHARS = 100
#: The longest line of a target CSV, in bytes.
MAX_LINE_CHARS = 65_536
_CSV_CHUNK = 65_536


def check_target(T: Any, *, tol: float = ORTHONORMAL_TOL, name: str = "target") -> np.ndarray:
    """``T`` as a float64 rigid transform of shape (4, 4) or (K, 4, 4).

    Checked, all targets at once: finite, last row ``0 0 0 1``, rotation orthonormal with
    determinant +1 within ``tol``.  A torch tensor is read on the CPU.  Raises
    :class:`~fofly.errors.ArgumentTypeError` for non-numeric input and
    :class:`~fofly.errors.ArgumentValueError` (naming ``name`` and the first bad index)
    for a wrong shape or a pose that is not rigid.
    """
    if hasattr(T, "detach") and hasattr(T, "cpu"):
        T = T.detach().cpu().numpy()
    try:
        A = np.array(T, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ArgumentTypeError(f"{name} must be a numeric 4x4 array, got {T!r}: {exc}") from None
    if np.iscomplexobj(np.asarray(T)):
        raise ArgumentTypeError(f"{name} must be real, got a complex array")
    if A.ndim not in (2, 3) or A.shape[-2:] != (4, 4) or (A.ndim == 3 and A.shape[0] == 0):
        raise ArgumentValueError(f"{name} must have shape (4, 4) or (K, 4, 4), got {A.shape}")
    S = A.reshape(-1, 4, 4)
    R = S[:, :3, :3]
    finite: np.ndarray = np.asarray(np.isfinite(S).all((1, 2)))
    last: np.ndarray = np.abs(S[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(1) <= tol
    with np.errstate(invalid="ignore"):
        ortho = np.abs(R.transpose(0, 2, 1) @ R - np.eye(3)).max((1, 2))
        det = np.linalg.det(np.where(finite[:, None, None], R, 0.0))
    good = finite & last & (ortho <= tol) & (np.abs(det - 1.0) <= tol)
    for k in np.flatnonzero(~good)[:1]:
        where = name if A.ndim == 2 else f"{name}[{k}]"
        if not finite[k]:
            raise ArgumentValueError(f"{where} must be finite, got {S[k].tolist()}")
        if not last[k]:
            raise ArgumentValueError(
                f"{where} is not a rigid transform: last row {S[k, 3].tolist()} != [0, 0, 0, 1]"
            )
        if not ortho[k] <= tol:
            raise ArgumentValueError(
                f"{where} is not a rigid transform: its rotation is not orthonormal "
                f"(max |R^T R - I| = {ortho[k]:.3g} > {tol:g})"
            )
        if not abs(det[k] - 1.0) <= tol:
            raise ArgumentValueError(
                f"{where} is not a rigid transform: det(R) = {det[k]:.6g}, expected +1 "
                "(a reflection?)"
            )
    return A


# -- target files and positions --------------------------------------------------------------
def pose_from_xyz(
    xyz: Any, *, quat: Any = None, rpy: Any = None, degrees: bool = False
) -> np.ndarray:
    """Poses ``(..., 4, 4)`` from positions ``(..., 3)`` and a quaternion ``(..., 4)`` (w x y z)
    or roll-pitch-yaw ``(..., 3)`` (URDF convention); neither means the identity rotation."""
    from scipy.spatial.transform import Rotation

    p = np.asarray(xyz, dtype=np.float64)
    if p.shape[-1:] != (3,) or not np.all(np.isfinite(p)):
        raise ArgumentValueError(
            f"a position must be 3 finite numbers x y z, got {_first_bad(p, 3)}"
        )
    lead = p.shape[:-1]
    if quat is not None and rpy is not None:
        raise ArgumentValueError(
            "give the orientation as a quaternion or as roll-pitch-yaw, not both"
        )
    if quat is not None:
        q = np.asarray(quat, dtype=np.float64)
        norm = np.linalg.norm(q, axis=-1) if q.shape[-1:] == (4,) else None
        if norm is None or not np.all(np.isfinite(q)) or np.any(norm < 1e-9):
            raise ArgumentValueError(
                f"a quaternion must be 4 finite numbers w x y z, not all 0; got {_first_bad(q, 4)}"
            )
        R = Rotation.from_quat(q.reshape(-1, 4), scalar_first=True).as_matrix()
    elif rpy is not None:
        a = np.asarray(rpy, dtype=np.float64)
        if a.shape[-1:] != (3,) or not np.all(np.isfinite(a)):
            raise ArgumentValueError(
                f"roll-pitch-yaw must be 3 finite numbers, got {_first_bad(a, 3)}"
            )
        R = Rotation.from_euler("xyz", a.reshape(-1, 3), degrees=degrees).as_matrix()
    else:
        R = np.broadcast_to(np.eye(3), (max(1, math.prod(lead)), 3, 3))
    T = np.zeros((*lead, 4, 4))
    T[..., :3, :3] = R.reshape(*lead, 3, 3)
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def _first_bad(a: np.ndarray, n: int) -> str:
    """The first bad row of ``a`` (..., n) for a message (not the whole array)."""
    if a.ndim <= 1 or a.shape[-1:] != (n,):
        return str(a.tolist()) if a.size <= 16 else f"shape {a.shape}"
    rows = a.reshape(-1, n)
    bad = ~np.isfinite(rows).all(1) | (np.abs(rows).sum(1) < 1e-9 if n == 4 else False)
    k = int(np.argmax(bad))
    return f"{rows[k].tolist()} at index {k}"


def _rows_to_poses(A: np.ndarray, where: str, degrees: bool) -> np.ndarray:
    if A.ndim == 2 and A.shape == (4, 4):
        return A
    if A.ndim == 3 and A.shape[1:] == (4, 4):
        return A
    if A.ndim in (1, 2) and A.shape[-1] in (6, 7):
        rows = A.reshape(-1, A.shape[-1])
        _check_rows(rows, where, lambda k: f"row {k}" if A.ndim == 2 else "the row")
        if A.shape[-1] == 7:
            return pose_from_xyz(A[..., :3], quat=A[..., 3:])
        return pose_from_xyz(A[..., :3], rpy=A[..., 3:], degrees=degrees)
    raise ArgumentValueError(
        f"{where}: expected a 4x4, a (K, 4, 4) stack, (K, 7) rows x y z qw qx qy qz or "
        f"(K, 6) rows x y z roll pitch yaw; got shape {A.shape}"
    )


def _bad_rows(rows: np.ndarray) -> np.ndarray:
    """``(K,)`` bool: the rows ``(K, 6|7)`` that are not finite or have a zero quaternion."""
    bad = ~np.isfinite(rows).all(axis=1)
    if rows.shape[1] == 7:
        bad |= np.linalg.norm(np.where(bad[:, None], 1.0, rows[:, 3:]), axis=1) < 1e-9
    return bad


def _check_rows(rows: np.ndarray, where: str, row_name: Any) -> None:
    """Refuse the first row ``(K, 6|7)`` that is not finite or has a zero quaternion
    (:func:`_bad_rows`); ``row_name(k)`` names row ``k`` (``"row 3"``, ``"line 5"``)."""
    for k in np.flatnonzero(_bad_rows(rows))[:1]:
        values = " ".join(f"{v:.6g}" for v in rows[k])
        reason = (
            "is not finite"
            if not np.isfinite(rows[k]).all()
            else "has a zero quaternion (qw qx qy qz all 0)"
        )
        raise ArgumentValueError(f"{where}: {row_name(int(k))} {reason}: {values}")


def _numeric(obj: Any, where: str) -> np.ndarray:
    try:
        A = np.asarray(obj, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise ArgumentValueError(
            f"{where}: expected numbers in nested lists of equal lengths, got {_excerpt(str(obj))}"
        ) from None
    return A


def _excerpt(text: str, limit: int = 60) -> str:
    """``text`` quoted, cut to ``limit`` characters (a message stays one short line)."""
    return repr(text if len(text) <= limit else text[:limit] + "...")


def _where(source: str | None) -> str:
    return "the target" if source is None else f"targets file {source!r}"


# -- JSON --------------------------------------------------------------------------------------
class _BadToken(Exception):
    def __init__(self, token: str, reason: str) -> None:
        super().__init__(token)
        self.token, self.reason = token, reason


def _json_number(token: str) -> float:
    if len(token) > MAX_NUMBER_CHARS:
        raise _BadToken(
            token, f"a number of {len(token):,} characters (at most {MAX_NUMBER_CHARS})"
        )
    value = float(token)
    if not math.isfinite(value):
        raise _BadToken(token, f"{_excerpt(token)} is out of the float64 range")
    return value


def _json_constant(token: str) -> float:
    raise _BadToken(token, f"{token} is not a finite number")


def _line_col(text: str, pos: int) -> str:
    line = text.count("\n", 0, pos) + 1
    return f"line {line}, column {pos - (text.rfind(chr(10), 0, pos) + 1) + 1}"


def _parse_json(text: str, where: str) -> Any:
    """JSON text of numbers in nested lists, with a depth cap checked before parsing and
    every number a finite float64 of at most :data:`MAX_NUMBER_CHARS` characters."""
    # nesting depth, outside strings, by a vectorised count (no recursion, no Python loop)
    bare = re.sub(r'"(?:[^"\\\n]|\\.)*"', '""', text)
    codes = np.frombuffer(bare.encode("utf-8", "surrogatepass"), dtype=np.uint8)
    step = np.isin(codes, (0x5B, 0x7B)).astype(np.int32) - np.isin(codes, (0x5D, 0x7D))
    if codes.size:
        depth = np.cumsum(step, dtype=np.int64)
        deep = depth > MAX_JSON_DEPTH
        if deep.any():
            pos = int(np.argmax(deep))
            line = bare.encode("utf-8", "surrogatepass")[:pos].count(b"\n") + 1
            raise ArgumentValueError(
                f"{where}: JSON nested over {MAX_JSON_DEPTH} deep at line {line} (a target needs 3)"
            )
    try:
        return json.loads(
            text, parse_float=_json_number, parse_int=_json_number, parse_constant=_json_constant
        )
    except json.JSONDecodeError as exc:
        raise ArgumentValueError(
            f"{where}: not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}"
        ) from None
    except _BadToken as exc:
        pos = text.find(exc.token)
        at = f" at {_line_col(text, pos)}" if pos >= 0 else ""
        raise ArgumentValueError(f"{where}: {exc.reason}{at}") from None
    except RecursionError:  # not reached under the depth cap; kept as a last guard
        raise ArgumentValueError(f"{where}: JSON nested too deeply") from None


# -- .npy --------------------------------------------------------------------------------------
def _read_npy(path: str, max_bytes: int) -> np.ndarray:
    """A numeric ``.npy`` array, its header checked before anything is allocated: a real
    numeric dtype, ``shape x itemsize`` within ``max_bytes`` and equal to the data in the
    file (no pickles, no object arrays)."""
    where = _where(path)
    fmt = np.lib.format
    with _open_regular(path, max_bytes) as fh:
        size = os.fstat(fh.fileno()).st_size
        try:
            version = fmt.read_magic(fh)
            if version == (1, 0):
                shape, fortran, dtype = fmt.read_array_header_1_0(fh, max_header_size=10_000)
            elif version in ((2, 0), (3, 0)):
                shape, fortran, dtype = fmt.read_array_header_2_0(fh, max_header_size=10_000)
            else:
                raise ValueError(f"unsupported .npy version {version}")
        except (ValueError, OSError, SyntaxError, TypeError) as exc:
            raise ArgumentValueError(
                f"{where}: not a .npy file ({_excerpt(str(exc), 120)})"
            ) from None
        if dtype.hasobject or dtype.kind not in "biuf" or dtype.fields is not None:
            raise ArgumentValueError(f"{where}: expected a real numeric array, got dtype {dtype}")
        count = math.prod(shape)
        nbytes = count * dtype.itemsize
        if nbytes > max_bytes:
            raise InputFileError(
                f"{where}: its header declares shape {shape} ({nbytes:,} bytes), over the "
                f"{max_bytes:,} accepted"
            )
        offset = fh.tell()
        if size - offset != nbytes:
            raise ArgumentValueError(
                f"{where}: its header declares shape {shape} ({nbytes:,} bytes of data) but "
                f"the file holds {size - offset:,}"
            )
        data = fh.read(nbytes)
    if len(data) != nbytes:
        raise ArgumentValueError(f"{where}: the file was cut while read")
    A = np.frombuffer(data, dtype=dtype, count=count)
    return A.reshape(shape, order="F" if fortran else "C").astype(np.float64)


def _open_regular(path: str, max_bytes: int) -> IO[bytes]:
    """``path`` opened for binary reading (:func:`fofly._io.open_regular`)."""
    return open_regular(path, max_bytes=max_bytes, what="targets file")


# -- CSV ---------------------------------------------------------------------------------------
#: The bytes of a targets CSV read as one group of whole lines: a group of plain rows is
#: converted in one call (:func:`_plain_rows`); in any other, the plain parts of down to
#: ``_CSV_PIECE`` lines are, and the rest is read line by line.
_CSV_GROUP_BYTES = 8 * 2**20
_CSV_PIECE = 1024


def _raw_lines(fh: IO[bytes]) -> Iterator[bytes]:
    """The raw lines of ``fh``, each at most :data:`MAX_LINE_CHARS` ``+ 1`` bytes."""
    while True:
        raw = fh.readline(MAX_LINE_CHARS + 1)
        if not raw:
            return
        yield raw


def _csv_lines(
    raws: Iterable[bytes], where: str, encoding: str, counter: list[int]
) -> Iterator[str]:
    """Decoded lines of a CSV file, each at most :data:`MAX_LINE_CHARS` bytes; ``counter[0]``
    is the number of the last line read."""
    codec = "utf-8-sig" if encoding.lower().replace("-", "") == "utf8" else encoding
    for raw in raws:
        counter[0] += 1
        if len(raw) > MAX_LINE_CHARS:
            raise ArgumentValueError(
                f"{where}: line {counter[0]} is over {MAX_LINE_CHARS:,} bytes long"
            )
        try:
            yield raw.decode(codec if counter[0] == 1 else encoding)
        except UnicodeDecodeError as exc:
            raise InputFileError(
                f"{where} is not {encoding} text: byte 0x{raw[exc.start]:02x} at line "
                f"{counter[0]}, column {exc.start + 1} (save it as {encoding})"
            ) from None


def _group(fh: IO[bytes]) -> tuple[bytes, list[bytes]]:
    """The next whole lines of ``fh``, about :data:`_CSV_GROUP_BYTES` of them: the bytes and
    the raw lines as :func:`_raw_lines` reads them (``b""`` and ``[]`` at the end)."""
    data = fh.read(_CSV_GROUP_BYTES)
    if data and not data.endswith(b"\n"):
        data += fh.readline(MAX_LINE_CHARS + 1)  # the rest of the last line
    parts = data.split(b"\n")
    lines = [p + b"\n" for p in parts[:-1]]
    if parts[-1]:  # the file's last line without a newline, or a line too long to end here
        lines.append(parts[-1])
    return data, lines


def _plain_rows(
    data: bytes, lines: list[bytes], idx: list[int], encoding: str
) -> np.ndarray | None:
    """The rows of a group of plain lines in one call: no quote or carriage return, no
    field over :data:`MAX_NUMBER_CHARS` bytes, text in ``encoding``, finite numbers in the
    ``idx`` columns, no blank line and no zero quaternion.  ``None`` for any other group,
    which is read line by line: the same values (numpy's parser rounds as Python's
    ``float`` does) and, for a bad line, the same error."""
    if b'"' in data or b"\r" in data:
        return None
    if max(map(len, lines)) > MAX_NUMBER_CHARS and (
        max(map(len, data.replace(b"\n", b",").split(b","))) > MAX_NUMBER_CHARS
    ):
        return None  # a field too long (or a line)
    try:
        text = data.decode(encoding)
        A = np.loadtxt(
            io.StringIO(text), delimiter=",", comments=None, usecols=idx, dtype=np.float64,
            ndmin=2, encoding=None,
        )  # fmt: skip
    except (UnicodeDecodeError, ValueError):
        return None
    if A.shape[0] != len(lines) or _bad_rows(A).any():
        return None  # a blank line skipped, or a row that is refused line by line
    return A


class _CsvRows:
    """The rows of a targets CSV after its header, converted group by group.

    A group of plain lines is converted in one call (:func:`_plain_rows`); a group that is
    not is halved until its plain parts are, down to :data:`_CSV_PIECE` lines, which are
    read line by line.  Rows read line by line are converted when they hold no fault, and
    otherwise (refused, naming the line) when :data:`_CSV_CHUNK` rows counted from the
    file's first row are read, so a file with several faults reports the one it always did.
    """

    def __init__(
        self, where: str, encoding: str, counter: list[int], header: list[str],
        names: tuple[str, ...],
    ) -> None:  # fmt: skip
        self.where, self.encoding, self.counter = where, encoding, counter
        self.header, self.names = header, names
        self.idx = [header.index(n) for n in names]
        self.need = max(self.idx) + 1
        self.chunks: list[np.ndarray] = []
        self.rows: list[list[str]] = []
        self.lines: list[int] = []
        self.done = 0  # rows converted since the last multiple of _CSV_CHUNK

    def group(self, data: bytes, lines: list[bytes]) -> None:
        """Convert one group (:func:`_group`): plain parts in one call each, in order."""
        todo = [(0, len(lines))]
        while todo:
            lo, hi = todo.pop()
            piece = lines[lo:hi]
            if not self.rows:  # no faulty row waits for its chunk's end
                whole = data if hi - lo == len(lines) else b"".join(piece)
                A = _plain_rows(whole, piece, self.idx, self.encoding)
                if A is not None:
                    self.chunks.append(A)
                    self.counter[0] += len(piece)
                    self.done = (self.done + len(piece)) % _CSV_CHUNK
                    continue
                if hi - lo > _CSV_PIECE:
                    mid = (lo + hi) // 2
                    todo += [(mid, hi), (lo, mid)]
                    continue
            self.by_line(piece)
            if self.rows:  # converted now if they hold no fault, else at the chunk's end
                try:
                    self.chunks.append(_csv_chunk(self.rows, self.lines, self.names, self.where))
                except ArgumentValueError:
                    continue
                self.done = (self.done + len(self.rows)) % _CSV_CHUNK
                self.rows, self.lines = [], []

    def by_line(self, raws: Iterable[bytes]) -> None:
        """Read raw lines one by one, as csv does (a quoted field may span lines)."""
        where, idx, need = self.where, self.idx, self.need
        for r in csv.reader(_csv_lines(raws, where, self.encoding, self.counter)):
            if len(r) < need or not r[idx[0]]:
                if not any(c.strip() for c in r):
                    continue  # a blank line
            if len(r) < need:
                raise ArgumentValueError(
                    f"{where}: line {self.counter[0]} has {len(r)} field(s), the header "
                    f"names {len(self.header)}"
                )
            self.rows.append([r[i] for i in idx])
            self.lines.append(self.counter[0])
            if self.done + len(self.rows) == _CSV_CHUNK:
                self.chunks.append(_csv_chunk(self.rows, self.lines, self.names, where))
                self.rows, self.lines, self.done = [], [], 0

    def array(self) -> np.ndarray:
        """Every row, ``(K, len(names))`` (the rows left converted, faults refused)."""
        if self.rows:
            self.chunks.append(_csv_chunk(self.rows, self.lines, self.names, self.where))
            self.rows, self.lines = [], []
        if not self.chunks:
            raise ArgumentValueError(f"{self.where}: no target rows")
        A = self.chunks[0] if len(self.chunks) == 1 else np.concatenate(self.chunks)
        self.chunks = []
        return A


def _read_csv(path: str, degrees: bool, max_bytes: int, encoding: str) -> np.ndarray:
    """Stream a targets CSV: rows are converted in chunks and the first bad row stops the
    read, so memory grows with the targets, not with the text or the errors (the rows:
    :class:`_CsvRows`).  From a group holding a quote on, the rest of the file is read line
    by line (a quoted field may span lines)."""
    where = _where(path)
    counter = [0]
    with _open_regular(path, max_bytes) as fh:
        reader = csv.reader(_csv_lines(_raw_lines(fh), where, encoding, counter))
        try:
            header = [h.strip().lower() for h in next(reader, [])]
            names = next((n for n in (_QUAT_COLUMNS, _RPY_COLUMNS) if set(n) <= set(header)), None)
            if names is None:
                shown = _excerpt(",".join(header), 120) if header else "nothing"
                raise ArgumentValueError(
                    f"{where}: the CSV header must name the columns {','.join(_QUAT_COLUMNS)} "
                    f"or {','.join(_RPY_COLUMNS)}; got {shown}"
                )
            rows = _CsvRows(where, encoding, counter, header, names)
            while True:
                data, group = _group(fh)
                if not group:
                    break
                if b'"' in data:
                    rows.by_line(itertools.chain(group, _raw_lines(fh)))
                    break
                rows.group(data, group)
            A = rows.array()
        except csv.Error as exc:
            raise ArgumentValueError(
                f"{where}: not readable CSV at line {counter[0]}: {_excerpt(str(exc), 120)}"
            ) from None
    if len(names) == 7:
        return pose_from_xyz(A[:, :3], quat=A[:, 3:])
    return pose_from_xyz(A[:, :3], rpy=A[:, 3:], degrees=degrees)


def _csv_chunk(
    rows: list[list[str]], lines: list[int], names: tuple[str, ...], where: str
) -> np.ndarray:
    """Rows of fields -> float64 ``(len(rows), len(names))``; the first bad field is refused
    with its line and column name."""
    try:
        A = np.array(rows, dtype=np.float64)
    except (ValueError, OverflowError):
        A = None
    if A is None or not np.isfinite(A).all():
        for r, line in zip(rows, lines, strict=True):
            for name, field in zip(names, r, strict=True):
                try:
                    bad = len(field) > MAX_NUMBER_CHARS or not math.isfinite(float(field))
                except ValueError:
                    bad = True
                if bad:
                    raise ArgumentValueError(
                        f"{where}: line {line}, column {name}: {_excerpt(field.strip())} is not "
                        "numeric (a finite float64 is expected)"
                    )
    assert A is not None
    _check_rows(A, where, lambda k: f"line {lines[k]}")
    return A


def read_targets(
    source: str,
    *,
    degrees: bool = False,
    max_bytes: int = MAX_TARGET_BYTES,
    encoding: str = "utf-8",
) -> np.ndarray:
    """Target poses from JSON text or a ``.json`` / ``.npy`` / ``.csv`` file (module doc).

    Files are read with bounds: a regular file (a FIFO or device is refused without
    blocking) of at most ``max_bytes`` bytes (:data:`MAX_TARGET_BYTES`; JSON at most
    :data:`MAX_JSON_BYTES`), text decoded as ``encoding`` (UTF-8, a byte order mark
    dropped), JSON nested at most :data:`MAX_JSON_DEPTH` deep, numbers of at most
    :data:`MAX_NUMBER_CHARS` characters that fit a float64, CSV lines of at most
    :data:`MAX_LINE_CHARS` bytes (streamed: the first bad row stops the read), and a ``.npy``
    header checked (real numeric dtype, ``shape x itemsize`` within the cap and equal to the
    data) before its data is read.  Every refusal is a :class:`~fofly.errors.FoflyError`
    (:class:`~fofly.errors.ArgumentValueError`, or :class:`~fofly.errors.InputFileError` for
    what is not a readable file) with one short message naming the file, the line or row,
    and the reason.
    """
    text = source.strip()
    if text.startswith("["):
        if len(text) > MAX_JSON_BYTES:
            raise ArgumentValueError(f"the target is over {MAX_JSON_BYTES:,} characters of JSON")
        obj = _parse_json(text, "the target")
        return _rows_to_poses(_numeric(obj, "the target"), "the target", degrees)
    path = Path(source)
    try:
        found = path.exists()
    except OSError:  # a name too long, ...
        found = False
    if not found:
        raise ArgumentValueError(
            f"no target file at {_excerpt(source, 300)} (and it is not JSON text)"
        )
    where = _where(source)
    suffix = path.suffix.lower()
    if suffix == ".npy":
        A = _read_npy(source, max_bytes)
    elif suffix == ".json":
        limit = min(max_bytes, MAX_JSON_BYTES)
        obj = _parse_json(
            read_text(source, max_bytes=limit, what="targets file", encoding=encoding), where
        )
        A = _numeric(obj, where)
    elif suffix == ".csv":
        T = _read_csv(source, degrees, max_bytes, encoding)
        return check_target(T, name=f"{where}: target")
    else:
        raise ArgumentValueError(
            f"{where}: target files are .npy, .json or .csv, got {suffix or 'no suffix'}"
        )
    return check_target(_rows_to_poses(A, where, degrees), name=f"{where}: target")
