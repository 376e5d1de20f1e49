"""Running the command line in-process, and what every invocation must satisfy."""

from __future__ import annotations

import contextlib
import io
import json
import os
from pathlib import Path

from jtfsim import cli
from jtfsim.errors import MESSAGE_LIMIT

# "error: " and a one-line message of at most MESSAGE_LIMIT characters
MAX_ERROR_LINE = len("error: ") + MESSAGE_LIMIT


def run_cli(*args: str, cwd: Path | None = None) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of `jtfsim ARGS` run in this process (in `cwd`)."""
    out, err = io.StringIO(), io.StringIO()
    previous = os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = cli.main([str(a) for a in args])
    finally:
        os.chdir(previous)
    return code, out.getvalue(), err.getvalue()


def assert_one_error_line(code: int, stderr: str, *fragments: str) -> str:
    """Exit 2 with one bounded `error: ...` line that contains every fragment; returns the line."""
    lines = stderr.splitlines()
    assert code == 2, stderr
    assert len(lines) == 1, stderr
    line = lines[0]
    assert line.startswith("error: ") and len(line) <= MAX_ERROR_LINE, line
    assert "Traceback" not in stderr
    for fragment in fragments:
        assert fragment in line, (fragment, line)
    return line


def snapshot(root: Path) -> dict[str, bytes | None]:
    """Every path under root: file contents, or None for a directory."""
    return {
        str(p.relative_to(root)): (None if p.is_dir() else p.read_bytes())
        for p in sorted(root.rglob("*"))
        if not p.is_symlink()
    }


def strict_json(path: Path):
    """Parse a JSON file, refusing NaN and Infinity (which strict JSON does not have)."""

    def refuse(name):
        raise ValueError(f"{path}: {name} is not JSON")

    return json.loads(path.read_text(), parse_constant=refuse)
