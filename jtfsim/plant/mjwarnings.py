"""MuJoCo's warnings inside jtfsim: kept in the process, never in MUJOCO_LOG.TXT, read per simulation.

MuJoCo reports a numerical failure (NaN, Inf or huge values in qpos, qvel, qacc or ctrl; a
singular inertia matrix) by counting a warning in the simulation's MjData and, the first
time, calling its warning handler, whose default prints and appends to MUJOCO_LOG.TXT in the
working directory. Importing this module installs a handler that keeps the latest messages
in memory instead. jtfsim's models also disable MuJoCo's automatic reset, which would put
the state silently back at the start: the bad values stay in the state, the run's per-tick
tests stop it, and the counts (`counts`, or `Batch.warning` for a batch) give the verdict.
"""

from __future__ import annotations

import collections

import mujoco
import numpy as np

# the latest messages MuJoCo's handler received (any simulation of the process)
recent: collections.deque[str] = collections.deque(maxlen=50)


def _keep(message: str) -> None:
    recent.append(message)


def install() -> None:
    """Route MuJoCo's warning handler into `recent` (idempotent)."""
    mujoco.set_mju_user_warning(_keep)


def counts(d: mujoco.MjData) -> np.ndarray:
    """(warning, [lastinfo, number]) of one MjData: the layout of `mujoco.batch.Batch.warning[i]`."""
    return np.array([[w.lastinfo, w.number] for w in d.warning], dtype=np.int64)


def describe(warning_counts: np.ndarray) -> str:
    """MuJoCo's text for every warning counted ("" if none), e.g. for a run's divergence."""
    texts = [
        f"{mujoco.mju_warningText(i, int(info))} ({int(number)} times)"
        if number > 1
        else mujoco.mju_warningText(i, int(info))
        for i, (info, number) in enumerate(np.asarray(warning_counts).reshape(-1, 2))
        if number
    ]
    return "; ".join(f"MuJoCo: {text}" for text in texts)


install()
