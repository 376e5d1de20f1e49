"""Run (or resume) a sweep: expand the cases, run what the log lacks, write the table and boundaries.

Outputs in the sweep directory:

- ``cases.jsonl``: the append-only log, one line per finished run, keyed by the hash of
  its resolved scenario; a rerun skips every key already there (resumable, Ctrl-C or kill);
- ``sweep.csv``: one row per case, in grid order (swept values, stable, rms_error_rad,
  max_abs_error_rad, growth_rate_per_s, divergence, gamma, achieved_norm, error);
- ``boundaries.json``: per torque-feedback type (and any other swept values), every
  stability transition between neighbouring grid points, refined by bisection in
  simulation, beside the linear prediction;
- ``sweep.yaml`` and ``base_scenario.yaml``: the sweep as run and its resolved base.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from jtfsim import outputs
from jtfsim import scenario as sc
from jtfsim.errors import JtfsimError, one_line
from jtfsim.formats import json_text, write_text_atomic
from jtfsim.limits import DEFAULT, Limits, check_cases, check_scenario, lanes_within
from jtfsim.sim import lockstep
from jtfsim.sweep.boundaries import BoundaryReport, boundaries
from jtfsim.sweep.cases import count, expand
from jtfsim.sweep.executors import EXECUTORS, DaskRunner, run_batched, run_serial
from jtfsim.sweep.log import CaseLog, CaseRecord, exclusive
from jtfsim.sweep.session import Session
from jtfsim.sweep.spec import SweepFile, base_file, load_sweep, with_overrides
from jtfsim.sweep.table import csv_text, table

LOG_NAME, TABLE_NAME, BOUNDARIES_NAME = "cases.jsonl", "sweep.csv", "boundaries.json"
MAX_WORKERS = 256  # threads or Dask workers one sweep may start


@dataclass
class SweepResult:
    """What a sweep produced: the table (one row per case) and the stability boundaries."""

    out_dir: Path
    columns: list[str]
    rows: list[dict[str, Any]]
    boundaries: BoundaryReport
    computed: int = 0  # cases run by this call
    reused: int = 0  # cases found finished in the log
    failed: int = 0  # cases recorded with an error
    sampled: list[str] = field(default_factory=list)  # the Monte Carlo keys
    swept: list[str] = field(default_factory=list)  # every key that varies: the grid's, then the sampled
    designs_computed: int = 0  # H-infinity syntheses run by this call (each distinct design once)
    probe_runs: int = 0  # probe and bisection runs made by this call for the boundaries (not cases)

    @property
    def table_path(self) -> Path:
        return self.out_dir / TABLE_NAME

    @property
    def boundaries_path(self) -> Path:
        return self.out_dir / BOUNDARIES_NAME


def run_sweep(
    sweep_path: str | Path,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    *,
    executor: str | None = None,
    batch_size: int = 128,
    limits: Limits = DEFAULT,
) -> SweepResult:
    """Run (or resume) a sweep into `out_dir`: sweep.csv, boundaries.json and the case log.

    executor: 'serial', 'batch' (default; `workers` threads) or 'dask' (default when
    `scheduler` is given: 'local' starts a LocalCluster of `workers` processes, anything
    else is an existing scheduler's address). Bad sweep files raise JtfsimError before
    anything is written, and so do `out_dir`s that break the output rules (jtfsim.outputs:
    a sweep resumes only in a sweep directory) and sweeps beyond `limits`. Interrupted, it
    leaves every finished case in the log; the same call again computes only the rest and
    ends with the same table.
    """
    spec, base = load_sweep(sweep_path)
    outputs.check(out_dir, kind="sweep", reuse=True)
    check_cases(count(spec), limits, where=f"{one_line(str(sweep_path), 120)}: grid")
    try:
        cases = expand(spec, base)
        for case in cases:
            if case.scenario is not None:
                check_scenario(case.scenario, limits, where=f"grid: case {one_line(case.values, 120)}")
        runs = [c.scenario for c in cases if c.scenario is not None]
        if spec.boundaries.enabled:  # the probes and bisection runs share the batches' limit
            bisection = sc.from_dict(with_overrides(base, spec.boundaries.set))
            check_scenario(bisection, limits, where="boundaries.set")
            runs.append(bisection)
    except JtfsimError as err:
        raise JtfsimError(one_line(f"{sweep_path}: {err}")) from None
    batch_size = lanes_within(runs, limits, batch_size)
    executor = executor or ("dask" if scheduler else "batch")
    if executor not in EXECUTORS:
        raise JtfsimError(f"executor {executor!r}: expected one of {', '.join(EXECUTORS)}")
    if executor == "dask" and not scheduler:
        raise JtfsimError("executor dask: give a scheduler address or 'local'")
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise JtfsimError(f"--workers {workers}: need 1 to {MAX_WORKERS}")
    dask_runner = None
    if executor == "serial":
        runner = run_serial
    elif executor == "batch":

        def runner(items, done):
            return run_batched(items, done, nthread=workers, batch_size=batch_size)

    else:  # connect first: an unreachable scheduler is bad input, and nothing is written
        runner = dask_runner = DaskRunner(scheduler, workers)
    try:
        outputs.claim_in_place(out_dir, kind="sweep", command="sweep")
        out = Path(out_dir)
        with exclusive(out):
            write_text_atomic(
                out / "sweep.yaml", yaml.safe_dump(_resolved_sweep(spec, sweep_path), sort_keys=False)
            )
            write_text_atomic(
                out / "base_scenario.yaml", yaml.safe_dump(sc.from_dict(base).to_dict(), sort_keys=False)
            )
            log = CaseLog(out / LOG_NAME)
            try:
                reused = sum(1 for key in {c.key for c in cases} if key in log)
                design_workers = workers or lockstep.default_threads()
                session = Session(log, runner, progress, design_workers)
                for case in cases:  # invalid scenarios are failed cases, recorded without running
                    if case.invalid and case.key not in log:
                        log.append(CaseRecord(case.key, error=case.invalid))
                session.run([c.item for c in cases if not c.invalid], "cases")
                case_runs = session.computed
                columns, rows = table(spec, cases, log)
                write_text_atomic(out / TABLE_NAME, csv_text(columns, rows))
                found = (
                    boundaries(spec, cases, log, session)
                    if spec.boundaries.enabled
                    else BoundaryReport(False)
                )
                write_text_atomic(out / BOUNDARIES_NAME, json_text(found.to_json()) + "\n")
            finally:
                log.close()
    finally:
        if dask_runner is not None:
            dask_runner.close()
    failed = sum(1 for r in rows if r["error"])
    return SweepResult(
        out,
        columns,
        rows,
        found,
        computed=case_runs,
        reused=reused,
        failed=failed,
        sampled=spec.sampled_keys(),
        swept=spec.swept_keys(),
        designs_computed=session.designs_computed,
        probe_runs=session.computed - case_runs,
    )


def _resolved_sweep(spec: SweepFile, path: str | Path) -> dict[str, Any]:
    data = spec.model_dump(mode="json")
    data["base"] = str(base_file(path, spec.base))
    return data
