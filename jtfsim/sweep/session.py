"""A sweep session: runs items through one executor, appending to the log, skipping what it holds."""

from __future__ import annotations

from collections.abc import Sequence

from jtfsim.sweep.cases import Item
from jtfsim.sweep.executors import Executor
from jtfsim.sweep.log import CaseLog, CaseRecord


class Session:
    """Every run of a sweep (cases, probes, bisections) goes through here, each key at most once."""

    def __init__(self, log: CaseLog, executor: Executor, progress: bool):
        self.log, self.executor, self.progress = log, executor, progress
        self.computed = 0  # runs made by this session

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
                self.executor(todo, done)
        finally:
            if own:
                bar.close()
