"""Logs of a joint, read and checked: CSV, NPZ, MAT or Parquet with named columns, or a run directory.

Columns (SI units, one row per control tick): ``t`` [s], the command ``u`` [N m], the rotor
angle ``theta`` [rad] as the encoder reads it, the sensor torque ``tau_s`` [N m] as the
sensor reads it; optional ``reference`` [rad]. ``--columns u=cmd,theta=enc`` maps other names.
A jtfsim run directory (its ``timeseries.*``) is a log too. Every check refuses in one line
naming the column and the rule; the size is checked from the file's size or header before
anything is read whole.
"""

from __future__ import annotations

import csv
import io
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from jtfsim.errors import JtfsimError, JtfsimWarning

REQUIRED = ("t", "u", "theta", "tau_s")
OPTIONAL = ("reference",)
MAX_ROWS = 10_000_000  # about 2.8 h at 1 kHz
MAX_CSV_BYTES = 512 * 1024**2  # a CSV is read whole as text: its size stands for its rows
JITTER = 0.01  # time steps within 1 % of the median are resampled onto the uniform grid, with a warning
HINT = "pass --allow-large to lift the limit"


@dataclass(frozen=True, eq=False)
class Log:
    """One checked log on a uniform time base: arrays of equal length, dt the sample period [s]."""

    source: str
    dt: float
    u: np.ndarray
    theta: np.ndarray
    tau_s: np.ndarray
    reference: np.ndarray | None
    run_directory: Path | None  # the run directory it came from (its scenario.yaml), if any

    @property
    def t(self) -> np.ndarray:
        """Times of the samples [s], from 0."""
        return np.arange(self.u.size) * self.dt


def parse_columns(mapping: str | None) -> dict[str, str]:
    """``u=cmd,theta=enc`` -> {"u": "cmd", "theta": "enc"}; unknown targets refused."""
    out: dict[str, str] = {}
    for item in (mapping or "").split(","):
        if not item.strip():
            continue
        key, sep, name = item.partition("=")
        key, name = key.strip(), name.strip()
        if not sep or not name or key not in REQUIRED + OPTIONAL:
            raise JtfsimError(
                f"--columns {item.strip()!r}: expected NAME=COLUMN with NAME one of {', '.join(REQUIRED + OPTIONAL)}"
            )
        out[key] = name
    return out


def _table_path(path: Path) -> Path:
    if path.is_dir():
        for ext in ("npz", "parquet", "mat", "csv"):
            if (path / f"timeseries.{ext}").is_file():
                return path / f"timeseries.{ext}"
        raise JtfsimError(f"{path}: a directory without timeseries.npz, .parquet, .mat or .csv")
    if not path.is_file():
        raise JtfsimError(f"{path}: no such log file")
    return path


def _rows_npz(path: Path) -> dict[str, tuple[int, ...]]:
    shapes = {}
    with zipfile.ZipFile(path) as archive:
        for name in archive.namelist():
            with archive.open(name) as member:
                major, _ = np.lib.format.read_magic(member)
                read = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
                shape, _, _ = read(member)
            shapes[name.removesuffix(".npy")] = shape
    return shapes


def _size_check(path: Path, max_rows: float) -> None:
    """Refuse a log beyond the limits from its size or header, before it is read."""
    ext = path.suffix.lower()
    if ext == ".csv":
        size = path.stat().st_size
        if size > MAX_CSV_BYTES * (max_rows / MAX_ROWS):
            raise JtfsimError(
                f"{path}: a CSV log of {size / 1024**2:.3g} MiB; the limit is "
                f"{MAX_CSV_BYTES / 1024**2:.0f} MiB ({HINT})"
            )
        return
    if ext == ".npz":
        shapes = _rows_npz(path).values()
    elif ext == ".mat":
        from scipy import io as sio

        shapes = [shape for _, shape, _ in sio.whosmat(path)]
    elif ext == ".parquet":
        import pyarrow.parquet as pq

        shapes = [(pq.read_metadata(path).num_rows,)]
    else:
        raise JtfsimError(f"{path}: unknown log format {ext or '(none)'!r}; expected .csv, .npz, .mat or .parquet")
    rows = max((int(np.prod(s)) for s in shapes), default=0)
    if rows > max_rows:
        raise JtfsimError(f"{path}: a log of {rows:.3g} rows; the limit is {MAX_ROWS:.3g} rows ({HINT})")


def _read_table(path: Path) -> dict[str, np.ndarray]:
    ext = path.suffix.lower()
    if ext == ".csv":
        text = path.read_text(encoding="utf-8", errors="replace")
        header = next(csv.reader(io.StringIO(text)), [])
        names = [h.strip() for h in header]
        try:
            data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2)
        except ValueError as err:
            raise JtfsimError(f"{path}: not a table of numbers below a header row ({err})") from None
        if data.size and data.shape[1] != len(names):
            raise JtfsimError(f"{path}: {len(names)} names in the header, {data.shape[1]} columns of numbers")
        return {name: data[:, i] for i, name in enumerate(names)}
    if ext == ".npz":
        with np.load(path, allow_pickle=False) as archive:
            return {k: np.asarray(archive[k]) for k in archive.files}
    if ext == ".mat":
        from scipy import io as sio

        return {k: np.asarray(v) for k, v in sio.loadmat(path).items() if not k.startswith("__")}
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    return {name: table.column(name).to_numpy() for name in table.column_names}


def read_log(source: str | Path, columns: dict[str, str] | None = None, max_rows: float = MAX_ROWS) -> Log:
    """Read and check one log (module doc); warnings for what it repairs, JtfsimError for what it cannot."""
    path = Path(source)
    table_path = _table_path(path)
    _size_check(table_path, max_rows)
    try:
        table = _read_table(table_path)
    except (OSError, zipfile.BadZipFile, ValueError) as err:
        if isinstance(err, JtfsimError):
            raise
        raise JtfsimError(f"{table_path}: cannot be read as a log ({type(err).__name__})") from None
    names = {key: (columns or {}).get(key, key) for key in REQUIRED + OPTIONAL}
    data = {}
    for key, name in names.items():
        if name not in table:
            if key in OPTIONAL:
                continue
            mapped = "" if name == key else f" (mapped from {key})"
            raise JtfsimError(
                f"{table_path}: no column {name!r}{mapped}; a log needs {', '.join(REQUIRED)} "
                "(--columns NAME=COLUMN maps others)"
            )
        column = np.asarray(table[name], dtype=float).reshape(-1) if np.size(table[name]) else np.zeros(0)
        data[key] = column
    lengths = {k: v.size for k, v in data.items()}
    if len(set(lengths.values())) != 1:
        raise JtfsimError(f"{table_path}: columns of unequal length {lengths}")
    n = lengths["t"]
    if n < 64:
        raise JtfsimError(f"{table_path}: {n} rows; identification needs at least 64 (better: 20 s of excitation)")
    for key, column in data.items():
        bad = ~np.isfinite(column)
        if bad.any():
            first = int(np.argmax(bad))
            raise JtfsimError(
                f"{table_path}: column {names[key]!r} has {int(bad.sum())} NaN or infinite values "
                f"(first at row {first + 1}); every value must be finite"
            )
    dt = _time_base(table_path, data["t"], names["t"])
    if not np.allclose(np.diff(data["t"]), dt, rtol=1e-6, atol=0.0):
        warnings.warn(
            f"{table_path}: the time base deviates from uniform by up to "
            f"{np.max(np.abs(np.diff(data['t']) - dt)) / dt:.2%} of the step; resampled onto a {dt:g} s grid",
            JtfsimWarning,
            stacklevel=2,
        )
        grid = data["t"][0] + np.arange(n) * dt
        data = {k: (v if k == "t" else np.interp(grid, data["t"], v)) for k, v in data.items()}
    for key in ("u", "theta", "tau_s"):
        if np.ptp(data[key]) == 0:
            raise JtfsimError(
                f"{table_path}: column {names[key]!r} is constant ({data[key][0]:g}); "
                "identification needs it to move (run the excitation)"
            )
    _clipping(table_path, data["u"], names["u"])
    run_dir = table_path.parent if table_path.stem == "timeseries" and (table_path.parent / "scenario.yaml").is_file() else None
    return Log(str(path), dt, data["u"], data["theta"], data["tau_s"], data.get("reference"), run_dir)


def _time_base(path: Path, t: np.ndarray, name: str) -> float:
    """The median step of a rising time base whose steps stay within JITTER of it; else a one-line error."""
    steps = np.diff(t)
    if not np.all(steps > 0):
        row = int(np.argmax(~(steps > 0))) + 2
        raise JtfsimError(f"{path}: column {name!r} does not increase at row {row}; the time base must rise")
    dt = float(np.median(steps))
    worst = float(np.max(np.abs(steps - dt)))
    if worst > JITTER * dt:
        row = int(np.argmax(np.abs(steps - dt))) + 2
        kind = "a gap" if steps[row - 2] > 1.5 * dt else "a non-uniform step"
        raise JtfsimError(
            f"{path}: {kind} in column {name!r} at row {row} ({steps[row - 2]:.6g} s against the median "
            f"{dt:.6g} s); the time base must be uniform to within {JITTER:.0%}"
        )
    return dt


def _clipping(path: Path, u: np.ndarray, name: str) -> None:
    """Warn when the command sits at its extreme for more than 0.1 % of the samples: a torque limit."""
    peak = float(np.max(np.abs(u)))
    at_peak = int(np.sum(np.abs(u) >= peak * (1 - 1e-9)))
    if at_peak > max(2, 1e-3 * u.size):
        warnings.warn(
            f"{path}: column {name!r} sits at ±{peak:g} in {at_peak} samples, as at a torque limit; "
            "the linear model cannot fit clipped stretches (lower the excitation)",
            JtfsimWarning,
            stacklevel=3,
        )
