"""Sweeps: one base scenario varied over a grid and seeded Monte Carlo draws, run at scale
(serial, lockstep batches, or Dask), resumable from an append-only log, with the stability
boundaries along one axis refined in simulation beside the linear model's prediction."""

from jtfsim.sweep.runner import BOUNDARIES_NAME, LOG_NAME, TABLE_NAME, SweepResult, run_sweep
from jtfsim.sweep.spec import load_sweep

__all__ = ["BOUNDARIES_NAME", "LOG_NAME", "TABLE_NAME", "SweepResult", "load_sweep", "run_sweep"]
