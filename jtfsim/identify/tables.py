"""The named columns of a log file (CSV, NPZ, MAT, Parquet), read within a budget that is checked first.

Only the columns a log needs are read; each is checked from the file's header or metadata
(its type: real numbers; its shape: a vector; its size) and the bytes of all of them summed,
before any data is read, so a file of a few MB that claims gigabytes, or holds many unused
arrays, is refused or skipped without being loaded. A name given twice in one file (a CSV
header, zip members, MAT variables, Parquet fields) is refused: which one was meant is not
known. A file no reader can make sense of is one line naming it and its format.
"""

from __future__ import annotations

import csv
import io
import math
import struct
import zipfile
from collections import Counter
from pathlib import Path
from typing import BinaryIO

import numpy as np

from jtfsim.errors import JtfsimError, one_line
from jtfsim.identify import mat_file

MAX_ROWS = 10_000_000  # about 2.8 h at 1 kHz
MAX_CSV_BYTES = 512 * 1024**2  # a CSV's size stands for its rows
MAX_HEADER_BYTES = 256 * 1024  # a CSV header line: a few thousand names
MAX_COLUMNS = 4096
MAX_DIRECTORY_BYTES = 1024**2  # a zip's central directory: about 20 000 members
MAX_FOOTER_BYTES = 2 * 1024**2  # a Parquet footer (schema, row groups): some 10 000 columns, 35 MB decoded
BYTES_PER_ROW = 5 * 8  # the five columns a log can use, as float64: the budget of what is read
HINT = "pass --allow-large to lift the limit"
_MAT_ITEMSIZE = {
    "double": 8, "single": 4, "int8": 1, "uint8": 1, "int16": 2, "uint16": 2,
    "int32": 4, "uint32": 4, "int64": 8, "uint64": 8,
}  # fmt: skip


def read_columns(path: Path, handle: BinaryIO, names: list[str], max_rows: float) -> dict[str, np.ndarray]:
    """The columns of `names` that the log at `path` (open as `handle`) holds, each a 1-D array."""
    reader = {".csv": _csv, ".npz": _npz, ".mat": _mat, ".parquet": _parquet}.get(path.suffix.lower())
    if reader is None:
        raise JtfsimError(
            f"{path}: unknown log format {path.suffix or '(none)'!r}; expected .csv, .npz, .mat or .parquet"
        )
    budget = _Budget(path, max_rows)
    try:
        return reader(path, handle, names, budget)
    except (JtfsimError, MemoryError):
        raise
    except Exception as err:  # the four formats' decoders raise many types for a damaged file
        what = path.suffix.lower().lstrip(".").upper()
        raise JtfsimError(
            f"{path}: cannot be read as {what} ({one_line(f'{type(err).__name__}: {err}', 120)})"
        ) from None


class _Budget:
    """The rows and bytes a log may hold, refused in one line before they are read."""

    def __init__(self, path: Path, max_rows: float):
        self.path, self.max_rows, self.spent = path, max_rows, 0

    def rows(self, rows: int) -> None:
        if rows > self.max_rows:
            raise JtfsimError(f"{self.path}: a log of {rows:,} rows; the limit is {MAX_ROWS:,} rows ({HINT})")

    def take(self, name: str, rows: int, itemsize: int) -> None:
        """Count one column of `rows` values of `itemsize` bytes."""
        self.rows(rows)
        self.spent += rows * itemsize
        if self.spent > BYTES_PER_ROW * self.max_rows:
            raise JtfsimError(
                f"{self.path}: column {name!r} brings what is read to {self.spent / 1024**2:.4g} MiB; "
                f"the limit is {BYTES_PER_ROW * MAX_ROWS / 1024**2:.0f} MiB ({HINT})"
            )


def _unique(path: Path, names: list[str], what: str) -> None:
    repeated = [name for name, count in Counter(names).items() if count > 1]
    if repeated:
        raise JtfsimError(f"{path}: {what} {one_line(repeated[0], 80)!r} appears twice; names must be unique")


def _vector(path: Path, name: str, shape: tuple[int, ...]) -> int:
    """The length of a column of `shape`: a vector (at most one dimension above 1), else refused."""
    if sum(int(d) > 1 for d in shape) > 1:
        raise JtfsimError(f"{path}: column {name!r} has shape {tuple(shape)}; a column is a vector")
    return math.prod(int(d) for d in shape)


def _numbers(path: Path, name: str, found: str) -> JtfsimError:
    return JtfsimError(f"{path}: column {name!r} holds {one_line(found, 60)}; a column holds real numbers")


# -- CSV: a header row of names, then rows of numbers ------------------------------------------


def _csv(path: Path, handle: BinaryIO, names: list[str], budget: _Budget) -> dict[str, np.ndarray]:
    size = handle.seek(0, io.SEEK_END)
    if size > MAX_CSV_BYTES * (budget.max_rows / MAX_ROWS):
        raise JtfsimError(
            f"{path}: a CSV log of {size / 1024**2:.3g} MiB; the limit is {MAX_CSV_BYTES / 1024**2:.0f} MiB ({HINT})"
        )
    handle.seek(0)
    header = _line(path, handle, "the header")
    if header.count(b",") >= MAX_COLUMNS:
        raise JtfsimError(f"{path}: a header of more than {MAX_COLUMNS} names; a log has a few columns")
    text = header.decode("utf-8-sig", errors="replace")  # a spreadsheet's "CSV UTF-8" starts with a BOM
    found = [h.strip() for h in next(csv.reader([text]), [])]
    _unique(path, found, "the header name")
    start = handle.tell()
    first = _line(path, handle, "row 2")
    if first.strip() and first.count(b",") + 1 != len(found):
        raise JtfsimError(f"{path}: {len(found)} names in the header, {first.count(b',') + 1} numbers in row 2")
    handle.seek(start)
    rows = sum(chunk.count(b"\n") for chunk in iter(lambda: handle.read(1 << 20), b""))
    budget.rows(rows)  # one a line break (a last row without one is one over: no matter)
    wanted = [i for i, name in enumerate(found) if name in names]
    if not wanted:
        return {}
    for i in wanted:
        budget.take(found[i], rows, 8)
    handle.seek(start)
    text = io.TextIOWrapper(handle, "utf-8", "replace")
    try:
        data = np.loadtxt(text, delimiter=",", usecols=wanted, ndmin=2)
    except ValueError as err:
        raise JtfsimError(f"{path}: not a table of numbers below a header row ({one_line(err, 120)})") from None
    finally:
        text.detach()  # the caller closes the file
    return {found[i]: data[:, k] for k, i in enumerate(wanted)}


def _line(path: Path, handle: BinaryIO, what: str) -> bytes:
    line = handle.readline(MAX_HEADER_BYTES + 1)
    if len(line) > MAX_HEADER_BYTES:
        raise JtfsimError(f"{path}: {what} is longer than {MAX_HEADER_BYTES // 1024} KiB; a log has a few columns")
    return line


# -- NPZ: a zip of .npy members, each read lazily -----------------------------------------------


def _npz(path: Path, handle: BinaryIO, names: list[str], budget: _Budget) -> dict[str, np.ndarray]:
    _check_directory(path, handle)
    with zipfile.ZipFile(handle) as archive:
        members = {info.filename.removesuffix(".npy"): info for info in archive.infolist()}
        _unique(path, [info.filename.removesuffix(".npy") for info in archive.infolist()], "the member")
        wanted = [name for name in names if name in members]
        for name in wanted:
            with archive.open(members[name]) as member:
                shape, dtype = _npy_header(path, name, member)
            if dtype.kind not in "fiu":
                raise _numbers(path, name, f"dtype {dtype.str if dtype.fields is None else 'structured'}")
            budget.take(name, _vector(path, name, shape), dtype.itemsize)
        out = {}
        for name in wanted:
            with archive.open(members[name]) as member:
                out[name] = np.lib.format.read_array(member, allow_pickle=False).reshape(-1)
        return out


def _npy_header(path: Path, name: str, member) -> tuple[tuple[int, ...], np.dtype]:
    try:
        major, _ = np.lib.format.read_magic(member)
        read = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
        shape, _, dtype = read(member)
    except ValueError:
        raise JtfsimError(f"{path}: member {name!r} is not a NumPy array (.npy)") from None
    return shape, dtype


def _check_directory(path: Path, handle: BinaryIO) -> None:
    """Refuse a zip whose central directory (read whole by zipfile) is beyond MAX_DIRECTORY_BYTES."""
    size = handle.seek(0, io.SEEK_END)
    handle.seek(max(0, size - 22 - 65535))  # the end record, behind a comment of at most 64 KiB
    tail = handle.read()
    at = tail.rfind(b"PK\x05\x06")
    if at < 0 or len(tail) - at < 22:
        raise JtfsimError(f"{path}: not an NPZ file (no zip directory; save it with numpy.savez)")
    members, directory = struct.unpack("<10xHL6x", tail[at : at + 22])
    locator = tail[at - 20 : at] if at >= 20 else b""
    if (members == 0xFFFF or directory == 0xFFFFFFFF) and locator.startswith(b"PK\x06\x07"):
        (offset,) = struct.unpack("<8xQ4x", locator)  # zip64: the sizes are in its own end record
        handle.seek(offset)
        record = handle.read(56)
        if len(record) == 56 and record.startswith(b"PK\x06\x06"):
            members, directory = struct.unpack("<32xQQ8x", record)
    if directory > MAX_DIRECTORY_BYTES:
        raise JtfsimError(
            f"{path}: a zip directory of {directory / 1024**2:.3g} MiB ({members} members); a log has a few columns"
        )
    handle.seek(0)


# -- MAT: version 4 to 7, variables read by name ------------------------------------------------


def _mat(path: Path, handle: BinaryIO, names: list[str], budget: _Budget) -> dict[str, np.ndarray]:
    from scipy import io as sio

    head = handle.read(128)
    if head.startswith(b"\x89HDF") or head[124:128] in (b"\x00\x02IM", b"\x02\x00MI"):
        raise JtfsimError(f"{path}: a MATLAB -v7.3 (HDF5) file, which is not supported; save it with -v7")
    if mat_file.is_version_5(head):  # listed from the tags: scipy would inflate each variable to list it
        listed = [(v.name, v.shape, v.kind, v) for v in mat_file.variables(handle, MAX_COLUMNS + 1)]
    else:  # version 4: uncompressed, what scipy reads is bounded by the dimensions
        handle.seek(0)
        listed = [(name, shape, kind, None) for name, shape, kind in sio.whosmat(handle)]
    if len(listed) > MAX_COLUMNS:
        raise JtfsimError(f"{path}: more than {MAX_COLUMNS} variables; a log has a few columns")
    _unique(path, [name for name, _, _, _ in listed], "the variable")
    wanted = []
    for name, shape, kind, variable in listed:
        if name not in names:
            continue
        if kind not in _MAT_ITEMSIZE or variable is not None and variable.complex:
            raise _numbers(path, name, "complex numbers" if kind in _MAT_ITEMSIZE else f"a MATLAB {kind}")
        rows = _vector(path, name, shape)
        budget.take(name, rows, _MAT_ITEMSIZE[kind])
        if variable is not None and variable.stored > 8 * rows + 8:
            raise JtfsimError(
                f"{path}: variable {name!r} claims {variable.stored} bytes of data for {rows} values; "
                "the file is damaged"
            )
        wanted.append((name, variable))
    if not wanted:
        return {}
    chosen = [variable for _, variable in wanted]
    source = mat_file.subset(handle, chosen) if all(chosen) else handle
    source.seek(0)
    data = sio.loadmat(source, variable_names=[name for name, _ in wanted])
    out = {}
    for name, _ in wanted:
        values = data.get(name)
        if not isinstance(values, np.ndarray) or values.dtype.kind not in "fiu":
            raise _numbers(path, name, values.dtype.name if isinstance(values, np.ndarray) else type(values).__name__)
        out[name] = values.reshape(-1)
    return out


# -- Parquet: columns read by name --------------------------------------------------------------


def _parquet(path: Path, handle: BinaryIO, names: list[str], budget: _Budget) -> dict[str, np.ndarray]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    size = handle.seek(0, io.SEEK_END)
    handle.seek(max(0, size - 8))
    tail = handle.read()
    if len(tail) < 8 or tail[4:] != b"PAR1":
        raise JtfsimError(f"{path}: not a Parquet file (no footer; empty or cut short)")
    (footer,) = struct.unpack("<L", tail[:4])
    if footer > MAX_FOOTER_BYTES:
        raise JtfsimError(f"{path}: a Parquet footer of {footer / 1024**2:.3g} MiB; a log has a few columns")
    handle.seek(0)
    table = pq.ParquetFile(handle)
    schema = table.schema_arrow
    _unique(path, schema.names, "the field")
    wanted = [name for name in names if name in schema.names]
    for name in wanted:
        kind = schema.field(name).type
        if not (pa.types.is_integer(kind) or pa.types.is_floating(kind)):
            raise _numbers(path, name, f"Parquet {kind}")
        budget.take(name, table.metadata.num_rows, kind.bit_width // 8)
    if not wanted:
        return {}
    read = table.read(columns=wanted)
    return {name: read.column(name).to_numpy() for name in wanted}
