"""Executors: run a list of cases and report each record as it ends.

``serial`` (the single-run engine per case, the reference path), ``batch`` (the lockstep
engine on threads; the default) and ``dask`` (chunks of cases as tasks on a Dask cluster: a
LocalCluster or an existing scheduler's address). All give the same records, bit for bit.
An executor is called as ``executor(items, done)``; ``done(key, record)`` is called once per
item, a failing case with its error, and the others go on.

H-infinity filters are designed before the cases run, once per distinct design, in this
process (threads: each synthesis runs in a child process of its own) and through the
shared design cache, never by two workers racing on one key; Dask tasks carry their
designs, so a worker designs nothing.
"""

from __future__ import annotations

import concurrent.futures
import math
from collections.abc import Callable, Sequence
from typing import Any

from jtfsim import setup
from jtfsim.errors import JtfsimError
from jtfsim.hinf.cache import DesignCache, default_cache, design_key
from jtfsim.hinf.result import TorqueFilterDesign
from jtfsim.scenario import Hinf, Scenario
from jtfsim.sim import lockstep, single
from jtfsim.sim.result import CaseFailure
from jtfsim.sweep.cases import Item
from jtfsim.sweep.log import CaseRecord

Done = Callable[[str, CaseRecord], None]
Executor = Callable[[Sequence[Item], Done], None]
EXECUTORS = ("serial", "batch", "dask")


def error_text(err: BaseException) -> str:
    """One line for a failed case: the message of bad input, the type and message of anything else."""
    text = str(err).splitlines()[0] if str(err) else ""
    return text if isinstance(err, JtfsimError) else f"{type(err).__name__}: {text}"


def run_serial(items: Sequence[Item], done: Done, cache: DesignCache | None = None) -> None:
    """The reference path: the single-run engine per case, one after another (designs from `cache`)."""
    for key, scenario in items:
        try:
            metrics = single.run(setup.compile(scenario, cache=cache)).metrics
        except Exception as err:  # a failing case is recorded and the sweep goes on
            done(key, CaseRecord(key, error=error_text(err)))
            continue
        done(key, CaseRecord(key, metrics))


def hinf_keys(items: Sequence[Item]) -> dict[str, Scenario]:
    """Design key -> the first scenario needing it, for every H-infinity case (in order)."""
    keys: dict[str, Scenario] = {}
    for _, scenario in items:
        if isinstance(scenario.controller.torque_feedback, Hinf):
            keys.setdefault(design_key(scenario), scenario)
    return keys


def designs_needed(items: Sequence[Item], cache: DesignCache) -> dict[str, Scenario]:
    """Design key -> a scenario needing it, for every H-infinity design `cache` lacks."""
    return {key: s for key, s in hinf_keys(items).items() if cache.get(key) is None}


def _designs_for(chunk: Sequence[Item], designs: dict[str, Any]) -> dict[str, Any]:
    return {key: designs[key] for key in hinf_keys(chunk)}


def _design(scenario: Scenario) -> str | None:
    """Design one filter into the default cache; the error text if it cannot be designed."""
    try:
        setup.hinf_design(scenario)
    except Exception as err:  # recorded for every case that needs it
        return error_text(err)
    return None


def design_failures(items: Sequence[Item], nthread: int) -> dict[str, str]:
    """Design every filter the default cache lacks, once per key (threads); design key -> error."""
    needed = designs_needed(items, default_cache())
    if not needed:
        return {}
    with concurrent.futures.ThreadPoolExecutor(max(1, min(nthread, len(needed)))) as pool:
        errors = dict(zip(needed, pool.map(_design, needed.values()), strict=True))
    return {key: error for key, error in errors.items() if error is not None}


def run_batched(
    items: Sequence[Item],
    done: Done,
    nthread: int | None = None,
    batch_size: int = 128,
    cache: DesignCache | None = None,
    failed_designs: dict[str, str] | None = None,
) -> None:
    """Chunks of cases stepped in lockstep, each reported as it ends.

    `cache`: where designs are found (default: the process's, after designing what it
    lacks); `failed_designs`: design key -> the error of a design that failed.
    """
    threads = lockstep.default_threads() if nthread is None else nthread
    if cache is None and failed_designs is None:
        failed_designs = design_failures(items, threads)
    failed_designs = failed_designs or {}

    def compiled(item: Item) -> setup.Setup | str:
        scenario = item[1]
        if isinstance(scenario.controller.torque_feedback, Hinf) and design_key(scenario) in failed_designs:
            return failed_designs[design_key(scenario)]
        try:
            return setup.compile(scenario, cache=cache)
        except Exception as err:  # cannot be built (or its filter cannot be designed)
            return error_text(err)

    for start in range(0, len(items), batch_size):
        chunk = list(items[start : start + batch_size])
        if threads > 1 and len(chunk) > 1:  # model compilation frees the GIL
            with concurrent.futures.ThreadPoolExecutor(threads) as pool:
                setups = list(pool.map(compiled, chunk))
        else:
            setups = [compiled(item) for item in chunk]
        ready: list[tuple[str, setup.Setup]] = []
        for (key, _), built in zip(chunk, setups, strict=True):
            if isinstance(built, str):
                done(key, CaseRecord(key, error=built))
            else:
                ready.append((key, built))
        if not ready:
            continue
        reported: set[int] = set()

        def report(i: int, result, ready=ready, reported=reported) -> None:
            reported.add(i)
            key = ready[i][0]
            if isinstance(result, CaseFailure):
                done(key, CaseRecord(key, error=result.error))
            else:
                done(key, CaseRecord(key, result.metrics))

        try:
            lockstep.run_batch(
                [s for _, s in ready], nthread=nthread, keep_timeseries=False, on_result=report
            )
        except Exception:
            # something in the batch broke: isolate the cases it left, one by one
            run_serial([(k, s.scenario) for i, (k, s) in enumerate(ready) if i not in reported], done, cache)


def run_chunk(
    items: list[Item], nthread: int = 1, designs: dict[str, dict | str] | None = None
) -> tuple[list[CaseRecord], int]:
    """A Dask task: run a chunk of cases with the lockstep engine; (their records, designs made).

    `designs`: design key -> the design's JSON (or its error) for the chunk's H-infinity cases,
    so the worker needs no cache of its own.
    """
    cache, failed = DesignCache(None), {}
    for key, found in (designs or {}).items():
        if isinstance(found, str):
            failed[key] = found
        else:
            cache.add(key, TorqueFilterDesign.from_json(found))
    records: list[CaseRecord] = []
    run_batched(
        items,
        lambda key, record: records.append(record),
        nthread=nthread,
        batch_size=len(items) or 1,
        cache=cache,
        failed_designs=failed,
    )
    return records, cache.computed


class DaskRunner:
    """Chunks of cases as tasks on a Dask cluster: a LocalCluster ('local') or a scheduler address."""

    connect_timeout = "10s"

    def __init__(self, scheduler: str, workers: int | None = None, chunk_size: int = 32):
        from dask.distributed import Client, LocalCluster  # Dask only for --scheduler

        self.chunk_size = chunk_size
        self.designed = 0  # H-infinity designs the workers made
        self._cluster = None
        if scheduler == "local":
            self._cluster = LocalCluster(
                n_workers=workers or lockstep.default_threads(),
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
        designs = self._designs(items)
        futures = [
            self.client.submit(
                run_chunk,
                chunk,
                designs=_designs_for(chunk, designs),
                key=f"jtfsim-cases-{chunk[0][0]}-{len(chunk)}",
                pure=False,
            )
            for chunk in chunks
        ]
        try:
            for future in as_completed(futures):
                records, designed = future.result()
                self.designed += designed
                for record in records:
                    done(record.key, record)
        except BaseException:
            self.client.cancel(futures)
            raise

    def _designs(self, items: list[Item]) -> dict[str, dict[str, Any] | str]:
        """Design key -> JSON (or error) of every design the items need, designed here first.

        Here, not on the workers: synthesis runs in a child process, which a Dask worker
        process (a daemon) may not start; and one design per key, whatever the chunking.
        """
        failed = design_failures(items, lockstep.default_threads())
        cache = default_cache()
        return {
            key: failed[key] if key in failed else cache.get(key).to_json()  # type: ignore[union-attr]
            for key in hinf_keys(items)
        }

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()
