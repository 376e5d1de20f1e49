"""The lockstep engine's machinery: threads, pipelines, padded lane signals and the Batch call.

`jtfsim.sim.lockstep` steps its lanes through a persistent `mujoco.batch.Batch`; a lane MuJoCo
raised for is reported as a `CaseFailure`, and a run stops at the next block end once `cancel`
is set.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Sequence

import mujoco
import mujoco.batch
import numpy as np

from jtfsim.sim.monitor import Ending
from jtfsim.sim.result import CaseFailure, RunResult

Finish = Callable[[int, "RunResult | CaseFailure"], None]


def padded(columns: Sequence[np.ndarray | None], length: int) -> np.ndarray:
    """(tick, lane) array of per-lane series, zero after each one's end (and for None)."""
    out = np.zeros((length, len(columns)))
    for lane, column in enumerate(columns):
        if column is not None:
            out[: column.size, lane] = column
    return out


def default_threads() -> int:
    """CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def pipelines(members: list[int], nthread: int) -> list[tuple[list[int], int]]:
    """Split a lockstep group into two pipelines sharing the threads, or keep it whole.

    Two batches on two Python threads overlap one's controller arithmetic (Python, holding
    the GIL) with the other's physics (C, without it); with one batch a core idles while
    the controller runs. Each half gets half the threads.
    """
    if nthread < 2 or len(members) < 2:
        return [(members, max(1, nthread))]
    half = (len(members) + 1) // 2
    return [(members[:half], (nthread + 1) // 2), (members[half:], nthread // 2)]


class LaneRun:
    """One Batch of setups stepped in lockstep; `run()` reports each lane through `finish(j, result)`."""

    def __init__(self, setups: list, nthread: int, keep_timeseries: bool, finish: Finish):
        self.setups, self.nthread, self.keep_timeseries, self.finish = setups, nthread, keep_timeseries, finish
        self.n = len(setups)
        self.cancel: threading.Event | None = None  # set: stop at the next block end
        self.error: list[str | None] = [None] * self.n
        self.failed = np.zeros(self.n, bool)

    def run(self) -> None:  # pragma: no cover - each engine's own
        raise NotImplementedError

    def _call(self, method, ids, **kwargs) -> bool:
        """A Batch call; True if MuJoCo raised for some simulations, which are then marked failed."""
        try:
            method(ids, **kwargs)
        except mujoco.batch.SimulationError as err:
            for i in err.ids:
                self.error[i] = f"MuJoCo: {self.batch.error(int(i))}"
                self.failed[i] = True
            return True
        return False

    def _after_physics(self, k: int, lanes: Lanes, block_end: bool, last_ticks: set[int]) -> bool:
        """Limit cycles and full durations end after tick k's physics (as in the single engines);
        True once every lane has ended."""
        if not ((block_end and lanes.cycle.any()) or k in last_ticks):
            return False
        stop = [i for i in lanes.running() if self._late_ends(i, k, lanes.cycle)]
        return bool(stop) and lanes.end(stop)

    def _late_ends(self, i: int, k: int, cycle) -> bool:
        """The single engine's tests after tick k's physics for lane i (limit cycle, full duration)."""
        if cycle[i]:
            ending = self.monitors[i].limit_cycle_exit(k)
        elif k + 1 >= self.n_ticks[i]:
            ending = Ending("", k + 1)
        else:
            return False
        self.finish(i, self._result(i, ending))
        return True

    def _law_failure(self, i: int) -> CaseFailure | None:
        """Lane i as a CaseFailure if its law failed (a user's law raised: its NaN command ended it)."""
        reason = getattr(self.law, "failures", {}).get(i)
        return None if reason is None else CaseFailure(self.setups[i].scenario, reason)

    def _report_failures(self) -> None:
        """The lanes MuJoCo raised for, as CaseFailures."""
        for i in np.flatnonzero(self.failed):
            self.finish(int(i), CaseFailure(self.setups[i].scenario, self.error[i]))


class Lanes:
    """Which lanes still run, and the torque-limit blocks of each (the single engines' counters)."""

    def __init__(self, n: int, blocks_to_limit_cycle: np.ndarray):
        self.ended = np.zeros(n, bool)
        self.any_ended = False
        self.ids: np.ndarray | None = None  # the Batch ids still running (None: every simulation)
        self.saturated_in_block = np.zeros(n, bool)
        self.saturated_blocks = np.zeros(n, int)
        self.cycle = np.zeros(n, bool)  # lanes whose last block completed a limit cycle
        self.blocks_to_limit_cycle = blocks_to_limit_cycle

    def all_ok(self, ok: np.ndarray) -> bool:
        """Whether every lane still running passed a test (`ok` per lane)."""
        return bool((ok | self.ended).all()) if self.any_ended else bool(ok.all())

    def running(self) -> np.ndarray:
        return np.flatnonzero(~self.ended)

    def end(self, stop) -> bool:
        """Mark the lanes `stop` (indices or a mask) ended; True once every lane has."""
        self.ended[stop] = True
        if self.ended.all():
            return True
        self.any_ended, self.ids = True, np.flatnonzero(~self.ended).astype(np.int32)
        return False

    def block_end(self) -> None:
        """A saturation block ended: count it, and mark the lanes that completed a limit cycle."""
        self.saturated_blocks = np.where(self.saturated_in_block, self.saturated_blocks + 1, 0)
        self.saturated_in_block[:] = False
        np.greater_equal(self.saturated_blocks, self.blocks_to_limit_cycle, out=self.cycle)


def run_concurrently(runs: list[LaneRun]) -> None:
    """Run lockstep batches on their own threads; Ctrl-C stops them all at the next check."""
    if len(runs) == 1:
        runs[0].run()
        return
    cancel = threading.Event()
    for run in runs:
        run.cancel = cancel
    errors: list[BaseException] = []

    def target(run: LaneRun) -> None:
        try:
            run.run()
        except BaseException as err:  # re-raised in the caller's thread
            errors.append(err)
            cancel.set()

    threads = [threading.Thread(target=target, args=(run,), daemon=True) for run in runs]
    for thread in threads:
        thread.start()
    try:
        for thread in threads:
            while thread.is_alive():
                thread.join(0.2)  # a timed join lets KeyboardInterrupt through
    except BaseException:
        cancel.set()
        for thread in threads:
            thread.join()
        raise
    if errors:
        raise errors[0]
