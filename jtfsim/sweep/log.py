"""cases.jsonl: the append-only log of finished runs that makes a sweep resumable."""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from jtfsim.errors import JtfsimError
from jtfsim.sim.result import RunMetrics


@dataclass(frozen=True)
class CaseRecord:
    """One finished run: its key, and its metrics or why it failed."""

    key: str
    metrics: RunMetrics | None = None
    error: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "metrics": None if self.metrics is None else self.metrics.to_json(),
            "error": self.error,
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> CaseRecord:
        """The record `to_json` wrote (TypeError/KeyError if `data` is not one)."""
        metrics = data["metrics"]
        return cls(
            str(data["key"]), None if metrics is None else RunMetrics.from_json(metrics), data["error"]
        )


class CaseLog:
    """One JSON line per finished run, appended and synced as each completes."""

    def __init__(self, path: Path):
        self.path = path
        self.records: dict[str, CaseRecord] = {}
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
                record = CaseRecord.from_json(json.loads(line))
            except (json.JSONDecodeError, TypeError, KeyError):
                continue  # a torn line from an older crash; the case is simply run again
            self.records[record.key] = record

    def __contains__(self, key: str) -> bool:
        return key in self.records

    def get(self, key: str) -> CaseRecord | None:
        return self.records.get(key)

    def append(self, record: CaseRecord) -> None:
        self.records[record.key] = record
        self._file.write(json.dumps(record.to_json(), sort_keys=True, allow_nan=True) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()


@contextlib.contextmanager
def exclusive(directory: Path) -> Iterator[None]:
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
