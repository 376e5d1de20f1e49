"""Hostile identification logs of every format, built cheaply: for the regression tests, the fuzz
profiles and the peak-memory measurement.

`build(directory, fmt, hostility, size)` writes one log and returns its path; `CASES` lists
(format, hostility, the fragment its refusal must contain, or None where the log is good).
A bomb that needs a large file is crafted from a header (a member that claims 1e10 rows, a
zip directory that claims 64 MiB) at size "small"; size "large" builds the real thing (tens
of unused members of 1e7 zeros, a 100 MB header) for the slow memory measurement.
"""

from __future__ import annotations

import struct
import warnings
import zipfile
from pathlib import Path

import numpy as np

FORMATS = ("csv", "npz", "mat", "parquet")
N = 2000  # rows of a good log: enough for every check before the fit (64), cheap to write
EPOCH = 1.7e9  # Unix time in 2023: float64 resolves 2.4e-7 s there
BIG = 10_000_000  # an unused member of this many zeros (80 MB once loaded)


def good_columns(n: int = N, t0: float = 0.0) -> dict[str, np.ndarray]:
    """A log's four columns: a time base at 1 kHz from t0 and three independent noises."""
    rng = np.random.default_rng(0)
    t = t0 + np.arange(n) * 1e-3
    return {"t": t, "u": rng.standard_normal(n), "theta": rng.standard_normal(n), "tau_s": rng.standard_normal(n)}


def _npy_member(archive: zipfile.ZipFile, name: str, descr, shape, data: bytes | None = None, zeros: int = 0):
    """One .npy member with the given header; its data bytes, or `zeros` zero bytes streamed."""
    with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
        np.lib.format.write_array_header_1_0(member, {"descr": descr, "fortran_order": False, "shape": shape})
        if data is not None:
            member.write(data)
        chunk = bytes(1 << 20)
        while zeros > 0:
            member.write(chunk[: min(zeros, len(chunk))])
            zeros -= len(chunk)


def _npz(path: Path, columns: dict[str, np.ndarray], compress: bool = False) -> zipfile.ZipFile:
    """An open NPZ archive holding `columns` (the caller adds members and closes it)."""
    archive = zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED)
    for name, values in columns.items():
        values = np.ascontiguousarray(values)
        _npy_member(archive, name, np.lib.format.dtype_to_descr(values.dtype), values.shape, values.tobytes())
    return archive


def _mat_element(name: str, values: np.ndarray) -> bytes:
    """The one variable's element of an uncompressed v5 MAT file (what follows the 128-byte header)."""
    import io

    from scipy import io as sio

    buffer = io.BytesIO()
    sio.savemat(buffer, {name: values}, do_compression=False, oned_as="column")
    return buffer.getvalue()[128:]


def _mat(path: Path, columns: dict, compress: bool = True) -> None:
    from scipy import io as sio

    sio.savemat(path, columns, do_compression=compress, oned_as="column")


def _parquet(path: Path, columns: dict, names: list[str] | None = None) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrays = [value if isinstance(value, pa.Array) else pa.array(value) for value in columns.values()]
    pq.write_table(pa.Table.from_arrays(arrays, names=names or list(columns)), path)


def _csv(path: Path, columns: dict, header: str | None = None, prefix: bytes = b"", digits: int = 17) -> None:
    names = list(columns)
    table = np.column_stack([columns[n] for n in names])
    body = "\n".join(",".join(f"{v:.{digits}g}" for v in row) for row in table)
    path.write_bytes(prefix + ((header or ",".join(names)) + "\n" + body + "\n").encode())


def write_good(path: Path, columns: dict) -> None:
    """`columns` as a log in the format of `path`'s suffix."""
    {"csv": _csv, "npz": lambda p, c: _npz(p, c).close(), "mat": _mat, "parquet": _parquet}[path.suffix[1:]](
        path, columns
    )


# (format, hostility, a fragment of the one-line refusal; None: the log is read, its columns intact)
CASES = [
    *[(fmt, kind, None) for kind in ("garbage", "empty", "truncated") for fmt in FORMATS],  # see MALFORMED
    ("npz", "not-npy-member", "is not a NumPy array"),
    ("mat", "v7.3", "-v7.3 (HDF5)"),
    ("csv", "header-bytes", "longer than 256 KiB"),
    ("csv", "header-names", "more than 4096 names"),
    ("csv", "rows", "10,000,001 rows; the limit is 10,000,000 rows"),
    ("npz", "rows", "the limit is 10,000,000 rows"),
    ("mat", "rows", "the limit is 10,000,000 rows"),
    ("parquet", "rows", "the limit is 10,000,000 rows"),
    ("npz", "bytes", "the limit is 381 MiB"),
    ("npz", "directory", "a zip directory of"),
    ("mat", "inflated", "claims 8388640 bytes of data for 4 values"),
    ("parquet", "footer", "a Parquet footer of"),
    ("mat", "variables", "more than 4096 variables"),
    ("npz", "unused-members", "ok"),
    ("mat", "unused-members", "ok"),
    ("parquet", "unused-members", "ok"),
    ("csv", "wrong-dtype", "not a table of numbers"),
    *[("npz", f"wrong-dtype-{kind}", "a column holds real numbers") for kind in ("void", "struct", "str", "complex", "object", "bool")],
    ("npz", "wrong-dtype-2-D", "a column is a vector"),
    *[("mat", f"wrong-dtype-{kind}", "a column holds real numbers") for kind in ("cell", "struct", "char", "sparse", "logical")],
    ("mat", "wrong-dtype-complex", "holds complex numbers; a column holds real numbers"),  # from its flags, unread
    *[("parquet", f"wrong-dtype-{kind}", "a column holds real numbers") for kind in ("string", "list", "struct", "bool")],
    *[(fmt, "duplicate", "appears twice; names must be unique") for fmt in FORMATS],
    ("csv", "bom", "ok"),
    *[(fmt, "epoch", "ok") for fmt in FORMATS],
    ("csv", "epoch-10-digits", "lack the resolution"),
]  # fmt: skip
MALFORMED = {"npz": "not an NPZ file", "mat": "cannot be read as MAT", "parquet": "not a Parquet file"}


def expected(fmt: str, hostility: str, fragment: str | None) -> str:
    """The refusal's fragment, or "ok" for a log that must be read."""
    if fragment is None:  # garbage, empty or truncated
        return MALFORMED.get(fmt, "not a table of numbers" if hostility == "truncated" else "no column 't'")
    return fragment


def build(directory: Path, fmt: str, hostility: str, size: str = "small") -> Path:
    """Write the hostile log (module doc) in `directory`; its path."""
    path = directory / f"log.{fmt}"
    cols = good_columns()
    large = size == "large"
    if hostility in ("garbage", "empty", "truncated"):
        write_good(path, cols)
        raw = path.read_bytes()
        content = {"garbage": b"this is not a log\n\x00\x01", "empty": b"", "truncated": raw[: len(raw) // 2]}
        if fmt == "csv" and hostility == "truncated":
            content["truncated"] = raw[: len(raw) // 2].rsplit(b",", 1)[0]  # a last row cut short
        path.write_bytes(content[hostility])
    elif hostility == "not-npy-member":
        archive = _npz(path, {k: v for k, v in cols.items() if k != "u"})
        archive.writestr("u.npy", b"PK not an array")
        archive.close()
    elif hostility == "v7.3":
        header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."
        path.write_bytes(header.ljust(116, b" ") + bytes(8) + b"\x00\x02IM" + b"\x89HDF\r\n\x1a\n" + bytes(400))
    elif hostility == "header-bytes":
        pairs = 25_000_000 if large else 75_000  # 100 MB of 50 M names, or 300 KB
        path.write_bytes(b"t,u,theta,tau_s," + b"ab,c" * pairs + b"\n1,2,3,4\n")
    elif hostility == "header-names":
        path.write_bytes(",".join(["t", "u", "theta", "tau_s"] + [f"x{i}" for i in range(5000)]).encode() + b"\n")
    elif hostility == "rows":
        _rows(path, fmt)
    elif hostility == "bytes":  # three float128 columns of 1e7 rows: 480 MB where 400 are allowed
        archive = _npz(path, {"t": cols["t"]})
        for name in ("u", "theta", "tau_s"):
            _npy_member(archive, name, "<f16", (BIG,), zeros=16 * BIG if large else 0)
        archive.close()
    elif hostility == "directory":
        _directory(path, cols, large)
    elif hostility == "footer" and large:  # 20 000 columns: a footer of 3.8 MB
        _parquet(path, {**cols, **{f"c{i}": np.zeros(N) for i in range(20_000)}})
    elif hostility == "footer":  # a footer that claims 1 GiB
        _parquet(path, cols)
        raw = path.read_bytes()
        path.write_bytes(raw[:-8] + struct.pack("<L", 1 << 30) + b"PAR1")
    elif hostility == "variables":  # more variables than a log has columns (large: 100 000), one element repeated
        _mat(path, cols, compress=False)
        path.write_bytes(path.read_bytes() + _mat_element("v", np.zeros(1)) * (100_000 if large else 4100))
    elif hostility == "inflated":
        _inflated_mat(path, cols, 800 * 1024**2 if large else 8 * 1024**2)
    elif hostility == "unused-members":
        _unused(path, fmt, cols, BIG if large else 1000)
    elif hostility.startswith("wrong-dtype"):
        _wrong(path, fmt, hostility.removeprefix("wrong-dtype").lstrip("-"), cols, large)
    elif hostility == "duplicate":
        _duplicate(path, fmt, cols)
    elif hostility == "bom":
        _csv(path, cols, prefix=b"\xef\xbb\xbf")
    elif hostility.startswith("epoch"):
        cols = good_columns(t0=EPOCH)
        if hostility == "epoch-10-digits":
            _csv(path, cols, digits=10)
        else:
            write_good(path, cols)
    else:
        raise ValueError(hostility)
    return path


def _rows(path: Path, fmt: str) -> None:
    """A log one row above the limit, claimed cheaply: a sparse CSV, headers, a small compressed column."""
    if fmt == "csv":
        with open(path, "wb") as fh:  # 1e7 rows after a sparse gap: the rows are counted, not parsed
            fh.write(b"t,u,theta,tau_s\n" + b"\n" * (BIG + 1))
    elif fmt == "npz":
        archive = _npz(path, {})
        for name in ("t", "u", "theta", "tau_s"):
            _npy_member(archive, name, "<f8", (10_000_000_000,))  # 80 GB claimed, none written
        archive.close()
    elif fmt == "mat":  # an uncompressed v5 variable whose dims say 2**31 - 1 rows
        element = bytearray(_mat_element("u", np.zeros(4)))
        at = element.index(struct.pack("<ii", 4, 1))
        element[at : at + 8] = struct.pack("<ii", 2**31 - 1, 1)
        header = bytearray(128)
        header[:116] = b"MATLAB 5.0 MAT-file".ljust(116)
        header[124:128] = b"\x00\x01IM"
        path.write_bytes(bytes(header) + bytes(element))
    else:
        import pyarrow as pa

        _parquet(path, {"t": pa.array(np.zeros(BIG + 1, np.int8))})  # 10 MB in memory, a few kB on disk


def _inflated_mat(path: Path, cols: dict, extra: int) -> None:
    """A compressed MAT whose variable u has 4 values by its dimensions, and `extra` bytes of zeros
    by its data tag: a few MB on disk, what the tag claims once read."""
    import zlib

    element = bytearray(_mat_element("u", np.zeros(4)))
    data_tag = len(element) - 8 - 32  # the real part's tag, before its 4 doubles
    element[data_tag + 4 : data_tag + 8] = struct.pack("<I", 32 + extra)
    element[4:8] = struct.pack("<I", len(element) - 8 + extra)
    deflate = zlib.compressobj(1)
    chunks = [deflate.compress(bytes(element))]
    zeros = bytes(1 << 20)
    chunks += [deflate.compress(zeros) for _ in range(extra >> 20)]
    compressed = b"".join(chunks) + deflate.flush()
    _mat(path, {k: v for k, v in cols.items() if k != "u"}, compress=True)
    path.write_bytes(path.read_bytes() + struct.pack("<II", 15, len(compressed)) + compressed)


def _directory(path: Path, cols: dict, large: bool) -> None:
    """An NPZ whose zip directory is over 1 MiB: claimed in its end record, or 40 000 real members."""
    archive = _npz(path, cols)
    if large:
        for i in range(40_000):
            archive.writestr(f"m{i:06d}.npy", b"")
    archive.close()
    if not large:
        raw = bytearray(path.read_bytes())
        at = raw.rindex(b"PK\x05\x06")
        raw[at + 12 : at + 16] = struct.pack("<L", 64 * 1024**2)
        path.write_bytes(bytes(raw))


def _unused(path: Path, fmt: str, cols: dict, rows: int) -> None:
    """A good log beside 40 (MAT: 30) unused columns of `rows` zeros each (Parquet: strings of
    rows / 8000 characters in each row): only the four are read."""
    if fmt == "npz":
        archive = _npz(path, cols, compress=True)
        for i in range(40):
            _npy_member(archive, f"unused{i}", "<f8", (rows,), zeros=8 * rows)
        archive.close()
    elif fmt == "mat":
        zeros = np.zeros(rows)
        _mat(path, {**cols, **{f"unused{i}": zeros for i in range(30)}})
    else:  # Parquet columns share one length: 40 unused columns of strings, 100 MB in all (large)
        text = ["x" * max(rows // 8000, 10)] * N  # 1250 characters a row at 1e7: 2.5 MB a column
        _parquet(path, {**cols, **{f"unused{i}": text for i in range(40)}})


def _wrong(path: Path, fmt: str, kind: str, cols: dict, large: bool) -> None:
    """The log with column u of a type or shape that is not a vector of real numbers."""
    rest = {k: v for k, v in cols.items() if k != "u"}
    if fmt == "csv":
        text = path.with_suffix(".tmp")
        _csv(text, cols)
        lines = text.read_text().splitlines()
        lines[5] = "0.004,abc,1,2"
        path.write_text("\n".join(lines) + "\n")
        text.unlink()
    elif fmt == "npz":
        archive = _npz(path, rest, compress=large)
        header = {
            "void": ("|V300", (BIG,)),
            "struct": ([("a", "<f8"), ("b", "<f8")], (N,)),
            "str": ("<U10", (N,)),
            "complex": ("<c16", (N,)),
            "object": ("|O", (N,)),
            "bool": ("|b1", (N,)),
            "2-D": ("<f8", (N, 2)),
        }[kind]
        # the header alone (large: a void member's 3 GB of zeros, 3 MB deflated): refused before its data is read
        _npy_member(archive, "u", *header, zeros=300 * BIG if large and kind == "void" else 0)
        archive.close()
    elif fmt == "mat":
        from scipy import sparse

        values = {
            "cell": np.array([np.zeros(BIG if large else N)] * (3 if large else 1) + [np.zeros(1)], dtype=object),
            "struct": {"a": np.zeros(N)},
            "char": "not numbers",
            "sparse": sparse.csc_matrix(np.eye(3)),
            "logical": np.zeros(N, bool),
            "complex": np.zeros(N) + 1j,
        }[kind]
        _mat(path, {**rest, "u": values})
    else:
        import pyarrow as pa

        values = {
            "string": pa.array(["x" * (50_000_000 if large else 10)] * 2 + ["y"] * (N - 2)),
            "list": pa.array([[1.0, 2.0]] * N),
            "struct": pa.array([{"a": 1.0}] * N),
            "bool": pa.array([True] * N),
        }[kind]
        _parquet(path, {**rest, "u": values})


def _duplicate(path: Path, fmt: str, cols: dict) -> None:
    """The log with a second column named u (its header, its zip, its variables, its schema)."""
    if fmt == "csv":
        _csv(path, {**cols, "u2": cols["theta"]}, header="t,u,theta,tau_s,u")
    elif fmt == "npz":
        archive = _npz(path, cols)
        with warnings.catch_warnings():  # zipfile warns of the duplicate name written on purpose
            warnings.simplefilter("ignore", UserWarning)
            _npy_member(archive, "u", "<f8", (N,), cols["theta"].tobytes())
        archive.close()
    elif fmt == "mat":
        _mat(path, cols, compress=False)
        path.write_bytes(path.read_bytes() + _mat_element("u", cols["theta"]))
    else:
        _parquet(path, {**cols, "u2": cols["theta"]}, names=["t", "u", "theta", "tau_s", "u"])

