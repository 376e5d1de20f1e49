"""Sweeps for the API: a sweep file run (or resumed) into a directory."""

from __future__ import annotations

from pathlib import Path

from jtfsim.limits import Limits
from jtfsim.sweep import SweepResult
from jtfsim.sweep import run_sweep as _run_sweep


def run_sweep(
    sweep_file: str | Path,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    executor: str | None = None,
    progress: bool = False,
    allow_large: bool = False,
) -> SweepResult:
    """Run (or resume) a sweep file: a base scenario over a grid and Monte Carlo draws.

    Parameters
    ----------
    sweep_file : str or pathlib.Path
        A sweep YAML file (``base:``, ``grid:``, ``monte_carlo:``, ``boundaries:``; README).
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
    return _run_sweep(
        sweep_file,
        out_dir,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        executor=executor,
        limits=Limits.of(allow_large),
    )
