"""A sweep session: runs items through one executor, appending to the log, skipping what it holds.

Before the runs of each call, the H-infinity designs they need are made (`designs.plan` and
`designs.make`: each once, on `design_workers` processes), so that no executor designs while it
runs; a case whose design fails is recorded with that error.
"""

from __future__ import annotations

from collections.abc import Sequence

from jtfsim.sweep import designs
from jtfsim.sweep.cases import Item
from jtfsim.sweep.executors import Executor
from jtfsim.sweep.log import CaseLog, CaseRecord


class Session:
    """Every run of a sweep (cases, probes, bisections) goes through here, each key at most once."""

    def __init__(self, log: CaseLog, executor: Executor, progress: bool, design_workers: int = 1):
        self.log, self.executor, self.progress = log, executor, progress
        self.design_workers = design_workers
        self.computed = 0  # runs made by this session
        self.designs_computed = 0  # H-infinity syntheses run for this session (cache misses)

    def bar(self, description: str, total: int | None = None, initial: int = 0, unit: str = "run"):
        """A progress bar (tqdm, on stderr), silent unless progress is on."""
        from tqdm import tqdm

        return tqdm(
            total=total,
            initial=initial,
            desc=description,
            unit=unit,
            disable=not self.progress,
            dynamic_ncols=True,
        )

    def run(self, items: Sequence[Item], description: str = "", bar=None) -> None:
        """Run the items the log does not hold yet (each key once), appending each as it ends."""
        todo, seen = [], set()
        for key, scenario in items:
            if key not in self.log and key not in seen:
                seen.add(key)
                todo.append((key, scenario))
        total = len({key for key, _ in items})
        own = bar is None
        if own:
            bar = self.bar(description, total, total - len(todo))
        try:

            def done(key: str, record: CaseRecord) -> None:
                self.log.append(record)
                self.computed += 1
                bar.update(1)

            if todo:
                todo = self._designed(todo, done)
            if todo:
                self.executor(todo, done)
        finally:
            if own:
                bar.close()

    def _designed(self, todo: list[Item], done) -> list[Item]:
        """Make the items' designs; record the items whose design failed, return the others."""
        found = designs.plan(todo)
        if found.missing:
            with self.bar("designs", len(found.missing), unit="design") as bar:
                designs.make(found, self.design_workers, on_design=lambda: bar.update(1))
        self.designs_computed += found.computed
        ready = []
        for key, scenario in todo:
            error = found.error(key)
            if error is None:
                ready.append((key, scenario))
            else:
                done(key, CaseRecord(key, error=error))
        return ready
