"""Sweeps: one base scenario varied over a grid (and seeded Monte Carlo), run at scale.

A sweep file (YAML; `base:` and `grid:` are the keys scripts rely on)::

    base: dynamic_load_0.7_unity.yaml        # a scenario file, relative to this file
    set: {duration_s: 6.0}                    # optional: overrides applied to every case
    grid:                                     # Cartesian product, first key slowest
      plant.link.load_inertia: [0.1, 0.3, 0.7, 1.0, 1.9]
      controller.torque_feedback: [none, unity]
      actuator.delay_s: {start: 0.0003, stop: 0.0007, num: 5}   # or a range (spacing: log)
    monte_carlo:                              # optional: seeded samples per grid point
      samples: 20
      seed: 1
      uniform: {plant.sensor.stiffness: [1.5e5, 2.5e5]}
      loguniform: {actuator.time_constant_s: [0.001, 0.002]}
    boundaries:                               # optional: the stability-boundary search
      axis: plant.link.load_inertia
      detect: probe                           # or table (no extra runs; see boundaries())
      tolerance: 0.002                        # relative width of the final bracket
      set: {duration_s: 20}                   # merged over BISECTION_SET, the bisection scenario

Outputs in the sweep directory:

- ``cases.jsonl``: the append-only log, one line per finished run, keyed by the hash of
  its resolved scenario; a rerun skips every key already there (resumable, Ctrl-C or kill);
- ``sweep.csv``: one row per case, in grid order (swept values, stable, rms_error_rad,
  max_abs_error_rad, growth_rate_per_s, divergence, error);
- ``boundaries.json``: per torque-feedback type (and any other swept values), every
  stability transition between neighbouring grid points, refined by bisection in
  simulation, beside the linear prediction (`linear.critical_load_inertias`);
- ``sweep.yaml`` and ``base_scenario.yaml``: the sweep as run and its resolved base.

Executors: ``serial`` (simulate.run per case, the reference path), ``batch`` (lockstep
`mujoco.batch.Batch` on threads, jtfsim.batch; the default) and ``dask`` (chunks of
cases as tasks on a Dask cluster: a LocalCluster or an existing scheduler's address).
All three give the same table, bit for bit.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import csv
import hashlib
import io
import itertools
import json
import math
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from jtfsim import scenario as sc
from jtfsim.errors import JtfsimError

AXIS = "plant.link.load_inertia"

# The bisection scenario: what makes the sign of the growth rate measurable near a
# boundary, where the loop's dominant pole sits on the unit circle and the error envelope
# barely grows or decays. A small step (no sine: its tracking residue is a floor the fit
# would see) excites the oscillatory mode once; afterwards the error is that mode alone,
# decaying or growing from a few mrad with nothing else left above round-off. Ten seconds
# give a five-second fit window (the later half) and a low threshold keeps the verdict's
# bias small: near the unity-gain boundary the growth rate rises by about 12 /s per
# kg m^2 (linear.closed_loop at 1.02 and 1.06 kg m^2), so 0.02 /s is 0.002 kg m^2 (0.2 %).
# Without JTF the critical 2.3 Hz mode's rate rises only ~0.6 /s per kg m^2 near 3.86 kg m^2,
# and the same threshold places that boundary about 1 % high.
BISECTION_SET: dict[str, Any] = {
    "duration_s": 10.0,
    "reference": {"type": "step", "amplitude": 0.01, "time_s": 0.1},
    "disturbance": {"type": "none"},
    "stability.growth_threshold_per_s": 0.02,
}

TABLE_METRICS = ("stable", "rms_error_rad", "max_abs_error_rad", "growth_rate_per_s", "divergence", "error")
EXECUTORS = ("serial", "batch", "dask")
LOG_NAME, TABLE_NAME, BOUNDARIES_NAME = "cases.jsonl", "sweep.csv", "boundaries.json"


# --- the sweep file ----------------------------------------------------------------------------


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Range(_Strict):
    """`num` values from `start` to `stop` inclusive, evenly spaced (or in ratio, spacing: log)."""

    start: float
    stop: float
    num: Annotated[int, Field(ge=2, le=100_000)]
    spacing: Literal["linear", "log"] = "linear"

    @model_validator(mode="after")
    def _positive_for_log(self) -> Range:
        if self.spacing == "log" and (self.start <= 0 or self.stop <= 0):
            raise ValueError(f"spacing: log needs start > 0 and stop > 0 (found {self.start}, {self.stop})")
        return self

    def values(self) -> list[float]:
        make = np.geomspace if self.spacing == "log" else np.linspace
        return [float(x) for x in make(self.start, self.stop, self.num)]


def _values_form(value: Any) -> str | None:
    if isinstance(value, Range | dict):
        return "range"
    return "list" if isinstance(value, list) else None


GridValues = Annotated[
    Annotated[list[Any], Tag("list")] | Annotated[Range, Tag("range")],
    Discriminator(
        _values_form,
        custom_error_type="grid_values",
        custom_error_message="expected a list of values or a range {start, stop, num}",
    ),
]


class MonteCarlo(_Strict):
    """Seeded random samples, the same draws at every grid point (common random numbers)."""

    samples: Annotated[int, Field(ge=1, le=1_000_000)]
    seed: Annotated[int, Field(ge=0)] = 0
    uniform: dict[str, tuple[float, float]] = {}
    loguniform: dict[str, tuple[float, float]] = {}

    @model_validator(mode="after")
    def _ranges(self) -> MonteCarlo:
        if not self.uniform and not self.loguniform:
            raise ValueError("give at least one range under uniform or loguniform")
        for kind, ranges in (("uniform", self.uniform), ("loguniform", self.loguniform)):
            for key, (lo, hi) in ranges.items():
                if not lo < hi:
                    raise ValueError(f"{kind}.{key}: need low < high (found [{lo}, {hi}])")
                if kind == "loguniform" and lo <= 0:
                    raise ValueError(f"loguniform.{key}: need low > 0 (found {lo})")
        both = set(self.uniform) & set(self.loguniform)
        if both:
            raise ValueError(f"{sorted(both)[0]}: under both uniform and loguniform")
        return self

    def draws(self) -> list[dict[str, float]]:
        """One mapping of key -> value per sample, keys in file order (uniform first)."""
        rng = np.random.default_rng(self.seed)
        columns = {}
        for key, (lo, hi) in self.uniform.items():
            columns[key] = rng.uniform(lo, hi, self.samples)
        for key, (lo, hi) in self.loguniform.items():
            columns[key] = np.exp(rng.uniform(math.log(lo), math.log(hi), self.samples))
        return [{key: float(v[i]) for key, v in columns.items()} for i in range(self.samples)]


class Boundaries(_Strict):
    """Where the verdict changes along `axis`: found on the grid, refined by bisection in simulation."""

    enabled: bool = True
    axis: str = AXIS
    detect: Literal["probe", "table"] = Field(
        "probe",
        description="find transitions among bisection-scenario runs at the grid points, or the table's",
    )
    tolerance: Annotated[float, Field(gt=0, lt=1)] = Field(
        0.002, description="stop when the bracket's relative width hi/lo - 1 is below this"
    )
    max_runs: Annotated[int, Field(ge=1, le=200)] = Field(40, description="bisection runs per transition")
    set: dict[str, Any] = Field(
        default_factory=lambda: dict(BISECTION_SET),
        description="overrides (dotted keys) that make each bisection run's verdict sensitive; "
        "merged over BISECTION_SET (give a key to change it)",
    )
    linear: bool = Field(True, description="compare with the linear prediction")

    @field_validator("set", mode="before")
    @classmethod
    def _over_defaults(cls, value: Any) -> Any:
        return {**BISECTION_SET, **value} if isinstance(value, dict) else value


class SweepFile(_Strict):
    base: str = Field(description="the base scenario file, relative to the sweep file")
    name: str | None = None
    set: dict[str, Any] = Field({}, description="overrides (dotted keys) applied to every case")
    grid: dict[str, GridValues] = {}
    monte_carlo: MonteCarlo | None = None
    boundaries: Boundaries = Boundaries()

    @model_validator(mode="after")
    def _cases(self) -> SweepFile:
        if not self.grid and self.monte_carlo is None:
            raise ValueError("give a grid or monte_carlo (or both)")
        for key, values in self.grid.items():
            if isinstance(values, list):
                if not values:
                    raise ValueError(f"grid.{key}: empty list")
                seen = set()
                for v in values:
                    text = _canonical(v)
                    if text in seen:
                        raise ValueError(f"grid.{key}: value {v!r} appears twice")
                    seen.add(text)
        keys = list(self.grid) + (
            list(self.monte_carlo.uniform) + list(self.monte_carlo.loguniform) if self.monte_carlo else []
        )
        for key in keys:
            if not key or any(not part for part in key.split(".")):
                raise ValueError(f"{key!r}: not a dotted scenario key")
        if len(set(keys)) != len(keys):
            dup = next(k for k in keys if keys.count(k) > 1)
            raise ValueError(f"{dup}: swept both by the grid and by monte_carlo")
        return self

    def swept_keys(self) -> list[str]:
        mc = list(self.monte_carlo.uniform) + list(self.monte_carlo.loguniform) if self.monte_carlo else []
        return list(self.grid) + mc


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def _format_validation(err: ValidationError) -> str:
    first = err.errors()[0]
    location = ".".join(str(p) for p in first["loc"] if p not in ("list", "range") and "[" not in str(p))
    if first["type"] == "extra_forbidden":
        return f"{location}: unknown key"
    value = first.get("input")
    shown = "" if isinstance(value, dict) else f" (found {value!r})"
    return f"{location or 'sweep'}: {first['msg'].removeprefix('Value error, ')}{shown}"


def load_sweep(path: str | Path) -> tuple[SweepFile, dict[str, Any]]:
    """The validated sweep file and its base scenario's data, or a one-line JtfsimError."""
    path = Path(path)
    data = sc.read_yaml(path)
    if not isinstance(data, dict):
        raise JtfsimError(f"{path}: expected a mapping at the top level, found {type(data).__name__}")
    try:
        spec = SweepFile.model_validate(data)
    except ValidationError as err:
        raise JtfsimError(f"{path}: {_format_validation(err)}") from None
    base_path = (path.parent / spec.base).resolve()
    if not base_path.is_file():
        raise JtfsimError(
            f"{path}: base: no scenario file {spec.base!r} next to the sweep file ({base_path})"
        )
    base = sc.read_yaml(base_path)
    try:
        base = _with(base, spec.set)
        sc.from_dict(base)
    except JtfsimError as err:
        raise JtfsimError(f"{path}: base {spec.base} with set: {err}") from None
    if spec.boundaries.enabled:
        try:
            sc.from_dict(_with(base, spec.boundaries.set))
        except JtfsimError as err:
            raise JtfsimError(f"{path}: boundaries.set: {err}") from None
    return spec, base


def _with(data: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """A copy of scenario data with dotted-key overrides set (each value replaces that key)."""
    out = json.loads(json.dumps(data))
    for key, value in overrides.items():
        sc.set_path(out, key, value)
    return out


# --- cases ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One scenario of a sweep: where it sits in the grid, its data and its key."""

    index: int
    values: dict[str, Any]  # swept key -> value
    data: dict[str, Any]
    key: str  # hash of the resolved scenario (of the raw data if it does not validate)
    invalid: str | None = None  # why the scenario does not validate

    @property
    def scenario(self) -> sc.Scenario:
        return sc.from_dict(self.data)


def make_case(index: int, values: dict[str, Any], data: dict[str, Any]) -> Case:
    """Validate a case's scenario; an invalid one is kept, with its error, as a failed case."""
    try:
        scenario = sc.Scenario.model_validate(data)
    except ValidationError as err:
        if err.errors()[0]["type"] == "extra_forbidden":  # a misspelt key, not a bad value
            raise JtfsimError(sc._format_error(err)) from None
        digest = hashlib.sha256(_canonical(data).encode()).hexdigest()[:16]
        return Case(index, values, data, f"invalid-{digest}", sc._format_error(err))
    return Case(index, values, scenario.to_dict(), scenario.digest())


def expand(spec: SweepFile, base: dict[str, Any]) -> list[Case]:
    """Every case of the sweep, grid order (first key slowest), Monte Carlo samples innermost."""
    axes = [
        (key, values.values() if isinstance(values, Range) else values) for key, values in spec.grid.items()
    ]
    draws = spec.monte_carlo.draws() if spec.monte_carlo else [{}]
    cases = []
    for point in itertools.product(*(values for _, values in axes)):
        grid_values = dict(zip((key for key, _ in axes), point, strict=True))
        for draw in draws:
            values = {**grid_values, **draw}
            try:
                cases.append(make_case(len(cases), values, _with(base, values)))
            except JtfsimError as err:
                raise JtfsimError(f"grid: case {values}: {err}") from None
    if cases and all(c.invalid for c in cases):
        raise JtfsimError(f"grid: no case is a valid scenario; case 0 {cases[0].values}: {cases[0].invalid}")
    return cases


# --- the append-only log ---------------------------------------------------------------------------


class CaseLog:
    """cases.jsonl: one JSON line per finished run, appended and synced as each completes."""

    def __init__(self, path: Path):
        self.path = path
        self.records: dict[str, dict[str, Any]] = {}
        if path.exists():
            self._read()
        self._file = open(path, "a", encoding="utf-8")  # noqa: SIM115 (closed in close())

    def _read(self) -> None:
        raw = self.path.read_bytes()
        # a kill mid-write leaves a partial last line: drop it, so the next append starts clean
        complete = raw[: raw.rfind(b"\n") + 1]
        if len(complete) != len(raw):
            with open(self.path, "r+b") as f:
                f.truncate(len(complete))
        for line in complete.decode("utf-8").splitlines():
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                continue  # a torn line from an older crash; the case is simply run again
            if isinstance(record, dict) and isinstance(record.get("key"), str):
                self.records[record["key"]] = record

    def __contains__(self, key: str) -> bool:
        return key in self.records

    def get(self, key: str) -> dict[str, Any] | None:
        return self.records.get(key)

    def append(self, record: dict[str, Any]) -> None:
        self.records[record["key"]] = record
        self._file.write(json.dumps(record, sort_keys=True, allow_nan=True) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()


@contextlib.contextmanager
def _exclusive(directory: Path) -> Iterator[None]:
    """One sweep at a time per directory (two appending to one log would interleave)."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
    with open(directory / ".lock", "w") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise JtfsimError(f"{directory}: another sweep is running in this directory") from None
        yield


# --- running cases -----------------------------------------------------------------------------------

Item = tuple[str, dict[str, Any]]  # (case key, scenario data)
Done = Callable[[str, dict[str, Any]], None]


def _record(key: str, metrics: dict | None = None, error: str | None = None) -> dict[str, Any]:
    return {"key": key, "metrics": metrics, "error": error}


def _error_text(err: BaseException) -> str:
    text = str(err).splitlines()[0] if str(err) else ""
    return text if isinstance(err, JtfsimError) else f"{type(err).__name__}: {text}"


def run_serial(items: Sequence[Item], done: Done) -> None:
    """The reference path: `simulate.run` per case, one after another."""
    from jtfsim import simulate

    for key, data in items:
        try:
            metrics = simulate.run(sc.from_dict(data)).metrics
        except Exception as err:  # a failing case is recorded and the sweep goes on
            done(key, _record(key, error=_error_text(err)))
            continue
        done(key, _record(key, metrics))


def run_batched(items: Sequence[Item], done: Done, nthread: int | None = None, batch_size: int = 128) -> None:
    """Chunks of cases stepped in lockstep (jtfsim.batch), each reported as it ends."""
    from jtfsim import batch, feedback
    from jtfsim import model as joint_model

    def prepare(item: Item):
        key, data = item
        try:
            scenario = sc.from_dict(data)
            return key, scenario, feedback.torque_filter(scenario), joint_model.build(scenario)
        except Exception as err:  # cannot be built (or its filter cannot be designed)
            return key, _error_text(err)

    threads = batch.default_threads() if nthread is None else nthread
    for start in range(0, len(items), batch_size):
        chunk = items[start : start + batch_size]
        if threads > 1 and len(chunk) > 1:  # model compilation frees the GIL
            with concurrent.futures.ThreadPoolExecutor(threads) as pool:
                prepared = list(pool.map(prepare, chunk))
        else:
            prepared = [prepare(item) for item in chunk]
        ready: list[tuple[str, sc.Scenario, Any, Any]] = []
        for entry in prepared:
            if len(entry) == 2:
                done(entry[0], _record(entry[0], error=entry[1]))
            else:
                ready.append(entry)
        if not ready:
            continue
        reported: set[int] = set()

        def report(i: int, result, ready=ready, reported=reported) -> None:
            reported.add(i)
            key = ready[i][0]
            if isinstance(result, batch.CaseFailure):
                done(key, _record(key, error=result.error))
            else:
                done(key, _record(key, result.metrics))

        try:
            batch.run_batch(
                [r[1] for r in ready],
                filters=[r[2] for r in ready],
                models=[r[3] for r in ready],
                nthread=nthread,
                keep_timeseries=False,
                on_result=report,
            )
        except Exception:
            # something in the batch broke: isolate the cases it left, one by one
            run_serial([(k, s.to_dict()) for i, (k, s, _, _) in enumerate(ready) if i not in reported], done)


def run_chunk(items: list[Item], nthread: int = 1) -> list[dict[str, Any]]:
    """A Dask task: run a chunk of cases with the batch engine, return their records."""
    records: list[dict[str, Any]] = []
    run_batched(
        items, lambda key, record: records.append(record), nthread=nthread, batch_size=len(items) or 1
    )
    return records


class DaskRunner:
    """Chunks of cases as tasks on a Dask cluster: a LocalCluster ('local') or a scheduler address."""

    connect_timeout = "10s"

    def __init__(self, scheduler: str, workers: int | None = None, chunk_size: int = 32):
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError as err:  # pragma: no cover - dask[distributed] is a dependency
            raise JtfsimError(f"--scheduler: dask.distributed is not available ({err})") from None
        self.chunk_size = chunk_size
        self._cluster = None
        if scheduler == "local":
            from jtfsim.batch import default_threads

            self._cluster = LocalCluster(
                n_workers=workers or default_threads(),
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
            )
            self.client = Client(self._cluster)
        else:
            try:
                self.client = Client(scheduler, timeout=self.connect_timeout)
            except (OSError, TimeoutError, ValueError) as err:
                raise JtfsimError(f"--scheduler {scheduler}: cannot connect ({err})") from None

    def __call__(self, items: Sequence[Item], done: Done) -> None:
        from dask.distributed import as_completed

        items = list(items)
        if not items:
            return
        n_workers = max(1, len(self.client.scheduler_info().get("workers", {})))
        # several chunks per worker, for balance, but big enough to amortise the lockstep tick
        size = max(1, min(self.chunk_size, math.ceil(len(items) / (2 * n_workers))))
        chunks = [items[i : i + size] for i in range(0, len(items), size)]
        futures = [
            self.client.submit(run_chunk, chunk, key=f"jtfsim-cases-{chunk[0][0]}-{len(chunk)}", pure=False)
            for chunk in chunks
        ]
        try:
            for future in as_completed(futures):
                for record in future.result():
                    done(record["key"], record)
        except BaseException:
            self.client.cancel(futures)
            raise

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


# --- the sweep ---------------------------------------------------------------------------------------


@dataclass
class SweepResult:
    """What a sweep produced: the table (one row per case) and the stability boundaries."""

    out_dir: Path
    columns: list[str]
    rows: list[dict[str, Any]]
    boundaries: dict[str, Any]
    computed: int = 0  # runs made by this call (cases and bisection)
    reused: int = 0  # cases found finished in the log
    failed: int = 0  # cases recorded with an error
    swept: list[str] = field(default_factory=list)

    @property
    def table_path(self) -> Path:
        return self.out_dir / TABLE_NAME

    @property
    def boundaries_path(self) -> Path:
        return self.out_dir / BOUNDARIES_NAME


class _Session:
    """Runs cases through one executor, appending to the log, skipping what it holds."""

    def __init__(self, log: CaseLog, runner: Callable[[Sequence[Item], Done], None], progress: bool):
        self.log, self.runner, self.progress = log, runner, progress
        self.computed = 0

    def bar(self, description: str, total: int | None = None, initial: int = 0):
        """A progress bar (tqdm, on stderr), silent unless progress is on."""
        from tqdm import tqdm

        return tqdm(
            total=total,
            initial=initial,
            desc=description,
            unit="run",
            disable=not self.progress,
            dynamic_ncols=True,
        )

    def run(self, items: Sequence[Item], description: str = "", bar=None) -> None:
        """Run the items the log does not hold yet (each key once), appending each as it ends."""
        todo, seen = [], set()
        for key, data in items:
            if key not in self.log and key not in seen:
                seen.add(key)
                todo.append((key, data))
        total = len({key for key, _ in items})
        own = bar is None
        if own:
            bar = self.bar(description, total, total - len(todo))
        try:

            def done(key: str, record: dict[str, Any]) -> None:
                self.log.append(record)
                self.computed += 1
                bar.update(1)

            if todo:
                self.runner(todo, done)
        finally:
            if own:
                bar.close()


def run_sweep(
    sweep_path: str | Path,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    *,
    executor: str | None = None,
    batch_size: int = 128,
) -> SweepResult:
    """Run (or resume) a sweep into `out_dir`: sweep.csv, boundaries.json and the case log.

    executor: 'serial', 'batch' (default; `workers` threads) or 'dask' (default when
    `scheduler` is given: 'local' starts a LocalCluster of `workers` processes, anything
    else is an existing scheduler's address). Bad sweep files raise JtfsimError before
    anything is written. Interrupted, it leaves every finished case in the log; the same
    call again computes only the rest and ends with the same table.
    """
    spec, base = load_sweep(sweep_path)
    try:
        cases = expand(spec, base)
    except JtfsimError as err:
        raise JtfsimError(f"{sweep_path}: {err}") from None
    executor = executor or ("dask" if scheduler else "batch")
    if executor not in EXECUTORS:
        raise JtfsimError(f"executor {executor!r}: expected one of {', '.join(EXECUTORS)}")
    if executor == "dask" and not scheduler:
        raise JtfsimError("executor dask: give a scheduler address or 'local'")
    if workers is not None and workers < 1:
        raise JtfsimError(f"--workers {workers}: need at least 1")
    dask_runner = None
    if executor == "serial":
        runner = run_serial
    elif executor == "batch":

        def runner(items, done):
            return run_batched(items, done, nthread=workers, batch_size=batch_size)

    else:  # connect first: an unreachable scheduler is bad input, and nothing is written
        runner = dask_runner = DaskRunner(scheduler, workers)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        with _exclusive(out):
            _write_text(
                out / "sweep.yaml", yaml.safe_dump(_resolved_sweep(spec, sweep_path), sort_keys=False)
            )
            _write_text(
                out / "base_scenario.yaml", yaml.safe_dump(sc.from_dict(base).to_dict(), sort_keys=False)
            )
            log = CaseLog(out / LOG_NAME)
            try:
                reused = sum(1 for key in {c.key for c in cases} if key in log)
                session = _Session(log, runner, progress)
                for case in cases:  # invalid scenarios are failed cases, recorded without running
                    if case.invalid and case.key not in log:
                        log.append(_record(case.key, error=case.invalid))
                session.run([(c.key, c.data) for c in cases if not c.invalid], "cases")
                columns, rows = table(spec, cases, log)
                _write_text(out / TABLE_NAME, _csv_text(columns, rows))
                found = (
                    boundaries(spec, cases, log, session) if spec.boundaries.enabled else {"enabled": False}
                )
                _write_text(out / BOUNDARIES_NAME, json.dumps(found, indent=2) + "\n")
            finally:
                log.close()
    finally:
        if dask_runner is not None:
            dask_runner.close()
    failed = sum(1 for r in rows if r["error"])
    return SweepResult(out, columns, rows, found, session.computed, reused, failed, spec.swept_keys())


def _resolved_sweep(spec: SweepFile, path: str | Path) -> dict[str, Any]:
    data = spec.model_dump(mode="json")
    data["base"] = str((Path(path).parent / spec.base).resolve())
    return data


def _write_text(path: Path, text: str) -> None:
    """Write a file whole or not at all (a temporary sibling renamed into place)."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


# --- the table -----------------------------------------------------------------------------------------


def table(spec: SweepFile, cases: Sequence[Case], log: CaseLog) -> tuple[list[str], list[dict[str, Any]]]:
    """One row per case, in grid order: case, key, swept values, verdict and error metrics."""
    swept = spec.swept_keys()
    columns = ["case", "key", *swept, *TABLE_METRICS]
    rows = []
    for case in cases:
        record = log.get(case.key) or _record(case.key, error="not run")
        metrics = record.get("metrics") or {}
        row = {"case": case.index, "key": case.key, **{k: case.values[k] for k in swept}}
        for name in TABLE_METRICS[:-1]:
            row[name] = metrics.get(name)
        row["error"] = record.get("error") or ""
        rows.append(row)
    return columns, rows


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)  # shortest text that reads back to the same float
    if isinstance(value, dict | list):
        return _canonical(value)
    return str(value)


def _csv_text(columns: list[str], rows: list[dict[str, Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row[c]) for c in columns])
    return buffer.getvalue()


# --- stability boundaries --------------------------------------------------------------------------------


def label(value: Any) -> str:
    """A swept value as text: strings as they are, mappings as compact JSON."""
    return value if isinstance(value, str) else _canonical(value)


def _feedback_label(data: dict[str, Any]) -> str:
    return label(data.get("controller", {}).get("torque_feedback", "none"))


def _between(lo: float, hi: float) -> float:
    return math.sqrt(lo * hi) if lo > 0 else 0.5 * (lo + hi)


def boundaries(spec: SweepFile, cases: Sequence[Case], log: CaseLog, session: _Session) -> dict[str, Any]:
    """Every stability transition along the axis, per group of the other swept values, refined.

    detect: probe (default) runs the bisection scenario at every grid point and looks for
    transitions among those verdicts; table uses the table's verdicts (no extra runs, but
    a threshold tuned for the table's scenario may hide a slowly growing mode).
    """
    cfg = spec.boundaries
    axis = cfg.axis
    out: dict[str, Any] = {
        "axis": axis,
        "detect": cfg.detect,
        "tolerance": cfg.tolerance,
        "bisection_set": cfg.set,
        "groups": [],
    }
    if axis not in spec.grid:
        out["note"] = f"{axis} is not swept by the grid: no boundaries"
        return out
    groups: dict[str, list[Case]] = {}
    for case in cases:
        others = {k: v for k, v in case.values.items() if k != axis}
        groups.setdefault(_canonical(others), []).append(case)

    probes: dict[str, Item] = {}  # case key -> the bisection scenario at its grid point
    if cfg.detect == "probe":
        for case in cases:
            if not case.invalid:
                item, _ = _bisection_item(case, axis, float(case.values[axis]), cfg)
                if item is not None:
                    probes[case.key] = item
        session.run(list(probes.values()), "boundary probes")

    searches = []
    for members in groups.values():
        points = []
        for case in sorted(members, key=lambda c: c.values[axis]):
            table_metrics = (log.get(case.key) or {}).get("metrics")
            probe = probes.get(case.key)
            metrics = (log.get(probe[0]) or {}).get("metrics") if probe else table_metrics
            if cfg.detect == "table" or probe is not None:
                if metrics is not None:  # failed runs are skipped: their neighbours are compared
                    points.append((float(case.values[axis]), bool(metrics["stable"]), case, metrics))
        group = {
            "torque_feedback": _feedback_label(members[0].data),
            "values": {k: v for k, v in members[0].values.items() if k != axis},
            "grid": [
                {"value": x, "stable": stable, "growth_rate_per_s": m.get("growth_rate_per_s")}
                for x, stable, _, m in points
            ],
            "transitions": [],
        }
        for (a, stable_a, case_a, _), (b, stable_b, _, _) in itertools.pairwise(points):
            if stable_a != stable_b:
                search = _Bisection(case_a, axis, a, b, stable_a, cfg, confirmed=cfg.detect == "probe")
                searches.append(search)
                group["transitions"].append(search)
        out["groups"].append(group)

    _refine(searches, session)
    linear = _linear_module() if cfg.linear and axis == AXIS else None
    for group, members in zip(out["groups"], groups.values(), strict=True):
        group["transitions"] = [s.summary() for s in group["transitions"]]
        if linear is not None:
            _add_linear(group, members, axis, linear)
    if cfg.linear and axis != AXIS:
        out["note"] = f"linear predictions are in {AXIS} only"
    return out


def _bisection_item(case: Case, axis: str, x: float, cfg: Boundaries) -> tuple[Item | None, str | None]:
    """The bisection scenario of `case` at axis value x, or why it is invalid."""
    data = _with(_with(case.data, cfg.set), {axis: x})
    probe = make_case(-1, {}, data)
    if probe.invalid:
        return None, probe.invalid
    return (probe.key, probe.data), None


class _Bisection:
    """One transition between neighbouring grid points, bracketed and halved in simulation."""

    def __init__(
        self, case: Case, axis: str, a: float, b: float, stable_a: bool, cfg: Boundaries, confirmed: bool
    ):
        self.case, self.axis, self.cfg = case, axis, cfg
        self.a, self.b, self.stable_a = a, b, stable_a
        self.lo, self.hi = a, b
        self.runs = 0
        self.growth: dict[float, float | None] = {}
        self.note = ""
        self.open = True
        # with probes the ends are already bisection-scenario verdicts; else run them first
        self.confirmed, self.stable_lo = confirmed, stable_a

    def pending(self) -> list[tuple[float, Item]]:
        """The runs this search needs next: both ends (unless confirmed), then the midpoint."""
        if not self.open:
            return []
        xs = [self.a, self.b] if not self.confirmed else [_between(self.lo, self.hi)]
        out = []
        for x in xs:
            item, error = _bisection_item(self.case, self.axis, x, self.cfg)
            if item is None:
                self.open, self.note = False, f"bisection scenario at {x!r} is invalid: {error}"
                return []
            out.append((x, item))
        return out

    def update(self, results: list[tuple[float, dict[str, Any]]]) -> None:
        verdicts = {}
        for x, record in results:
            self.runs += 1
            metrics = record.get("metrics")
            if metrics is None:
                self.open, self.note = False, f"bisection run at {x!r} failed: {record.get('error')}"
                return
            verdicts[x] = bool(metrics["stable"])
            self.growth[x] = metrics.get("growth_rate_per_s")
        if not self.confirmed:
            if verdicts[self.a] == verdicts[self.b]:
                self.open = False
                self.note = (
                    "the bisection scenario gives both neighbours the same verdict "
                    f"({'stable' if verdicts[self.a] else 'unstable'}): not refined"
                )
                return
            self.confirmed, self.stable_lo = True, verdicts[self.a]
        else:
            ((x, stable),) = verdicts.items()
            if stable == self.stable_lo:
                self.lo = x
            else:
                self.hi = x
        width = self.hi / self.lo - 1 if self.lo > 0 else self.hi - self.lo
        if width <= self.cfg.tolerance:
            self.open = False
        elif self.runs >= self.cfg.max_runs:
            self.open, self.note = False, f"stopped after max_runs = {self.cfg.max_runs}"

    def expected_runs(self) -> int:
        """About how many runs the search will take (for the progress bar)."""
        if self.lo <= 0:
            return 1
        halvings = math.log2(max(math.log(self.hi / self.lo) / math.log1p(self.cfg.tolerance), 1.0))
        return min(self.cfg.max_runs, math.ceil(halvings) + (0 if self.confirmed else 2))

    def summary(self) -> dict[str, Any]:
        refined = self.confirmed
        out = {
            "between": [self.a, self.b],
            "becomes": "unstable" if self.stable_a else "stable",
            "simulation": _between(self.lo, self.hi) if refined else None,
            "bracket": [self.lo, self.hi] if refined else None,
            "bracket_growth_rate_per_s": [self.growth.get(self.lo), self.growth.get(self.hi)]
            if refined
            else None,
            "runs": self.runs,
        }
        if self.note:
            out["note"] = self.note
        return out


def _refine(searches: list[_Bisection], session: _Session) -> None:
    """Advance every search a step at a time, all their runs in one executor call per step."""
    if not searches:
        return
    with session.bar("bisection", sum(s.expected_runs() for s in searches)) as bar:
        while True:
            wanted = [(s, x, item) for s in searches for x, item in s.pending()]
            if not wanted:
                break
            before = session.computed
            session.run([item for _, _, item in wanted], bar=bar)
            bar.update(len(wanted) - (session.computed - before))  # runs found in the log
            for search in searches:
                mine = [(x, session.log.get(item[0])) for s, x, item in wanted if s is search]
                if mine:
                    search.update(mine)


def _linear_module():
    try:
        from jtfsim.linear import critical_load_inertias
    except ImportError:
        return None
    return critical_load_inertias


def _add_linear(group: dict[str, Any], members: list[Case], axis: str, critical_load_inertias) -> None:
    """The linear model's transitions over the grid's range, and the nearest one to each found."""
    from jtfsim.feedback import torque_filter

    valid = [c for c in members if not c.invalid]
    if not valid:
        return
    xs = sorted(float(c.values[axis]) for c in valid)
    try:
        scenario = valid[0].scenario
        found = critical_load_inertias(scenario, torque_filter(scenario), xs[0], xs[-1], max(60, 4 * len(xs)))
    except Exception as err:  # recorded beside the simulation's result
        group["linear_error"] = _error_text(err)
        return
    group["linear_transitions"] = [
        {
            "load_inertia": t.load_inertia,
            "becomes": t.becomes,
            "dominant_frequency_hz": t.dominant_frequency_hz,
        }
        for t in found
    ]
    for transition in group["transitions"]:
        same = [t for t in found if t.becomes == transition["becomes"]]
        sim = transition["simulation"]
        mid = sim if sim is not None else _between(*transition["between"])
        if not same:
            transition["linear"] = None
            continue
        nearest = min(same, key=lambda t: abs(math.log(t.load_inertia / mid)))
        transition["linear"] = nearest.load_inertia
        if sim is not None:
            transition["relative_difference"] = sim / nearest.load_inertia - 1


# --- reading a finished sweep ------------------------------------------------------------------------------


def read_results(out_dir: str | Path) -> tuple[list[dict[str, str]], dict[str, Any]]:
    """sweep.csv rows (as text) and boundaries.json of a sweep directory."""
    out = Path(out_dir)
    with open(out / TABLE_NAME, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows, json.loads((out / BOUNDARIES_NAME).read_text())
