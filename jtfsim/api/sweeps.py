"""Sweeps for the API: a sweep file run (or resumed) into a directory."""

from __future__ import annotations

import numbers
from pathlib import Path
from typing import Any

from jtfsim.errors import expect
from jtfsim.limits import Limits
from jtfsim.sweep import SweepResult
from jtfsim.sweep import run_sweep as _run_sweep
from jtfsim.sweep.executors import DEFAULT_SCHEDULER_TIMEOUT_S


def run_sweep(
    sweep_file: str | Path,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    executor: str | None = None,
    progress: bool = False,
    allow_large: bool = False,
    overwrite: bool = False,
    scheduler_timeout_s: float = DEFAULT_SCHEDULER_TIMEOUT_S,
    client: Any = None,
) -> SweepResult:
    """Run (or resume) a sweep file: a base scenario over a grid and Monte Carlo draws.

    Parameters
    ----------
    sweep_file : str or pathlib.Path
        A sweep YAML file (``base:``, ``grid:``, ``monte_carlo:``, ``boundaries:``; docs/sweeps.md).
    out_dir : str or pathlib.Path
        Where ``cases.jsonl``, ``sweep.csv`` and ``boundaries.json`` go; an interrupted
        sweep resumes from the same directory and reruns nothing that finished.
    workers : int, optional
        Threads (batch engine) or Dask workers.
    scheduler : str, optional
        ``"local"`` for a local Dask cluster, or a scheduler address ``"tcp://host:8786"``.
    executor : str, optional
        ``"serial"``, ``"batch"`` (default without a scheduler) or ``"dask"``.
    progress : bool, optional
        A tqdm progress bar on stderr.
    allow_large : bool, optional
        Lift the size limits (cases, run length, design order), as ``--allow-large`` does.
    overwrite : bool, optional
        Start afresh in a directory jtfsim wrote (as ``--overwrite``): needed when `out_dir`
        holds a sweep of another sweep file, which is otherwise refused.
    scheduler_timeout_s : float, optional
        How long to wait for a worker at a scheduler address (or on `client`) before failing [s]
        (default 30).
    client : dask.distributed.Client or a Dask cluster object, optional
        Run on your own Dask cluster instead of naming a `scheduler`: a ``Client``, or a cluster
        object such as ``LocalCluster`` or dask-jobqueue's ``SLURMCluster`` (docs/cluster.md).
        jtfsim leaves it running. Needs the ``dask`` extra (``pip install -e '.[dask]'``).

    Returns
    -------
    SweepResult
        ``rows`` (one dict per case: the swept values, ``stable``, ``rms_error_rad``...),
        ``boundaries`` (stability transitions in simulation beside the linear prediction),
        ``computed``, ``reused``, ``failed``, ``designs_computed`` (H-infinity syntheses run).

    Raises
    ------
    JtfsimError
        A bad sweep file or base scenario (nothing is written), or an unreachable scheduler.

    Examples
    --------
    >>> result = run_sweep("sweep.yaml", "runs/sweep")  # doctest: +SKIP
    >>> [row["stable"] for row in result.rows]  # doctest: +SKIP
    """
    expect(sweep_file, str | Path, "sweep_file", "the path of a sweep YAML file")
    expect(out_dir, str | Path, "out_dir", "a directory path")
    if workers is not None:
        expect(workers, numbers.Integral, "workers", "a whole number or None")
    for name, value in (("scheduler", scheduler), ("executor", executor)):
        if value is not None:
            expect(value, str, name, "a string or None")
    for name, value in (("progress", progress), ("allow_large", allow_large), ("overwrite", overwrite)):
        expect(value, bool, name, "True or False")
    expect(scheduler_timeout_s, numbers.Real, "scheduler_timeout_s", "a number of seconds")
    return _run_sweep(
        sweep_file,
        out_dir,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        executor=executor,
        limits=Limits.of(allow_large),
        overwrite=overwrite,
        scheduler_timeout_s=float(scheduler_timeout_s),
        client=client,
    )
