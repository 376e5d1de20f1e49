"""What `jtfsim check PATH...` does (commands.py hands the parsed arguments over).

Every file is read and validated, and the JUnit target checked, before anything runs; then
one line per scenario (and per joint of an arm) `PASS` or `FAIL` with the reason, and a
summary line. The exit status follows mypy's and ruff's: 0 when every expectation holds,
1 when any does not, 2 for bad input (`main`'s error path).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from jtfsim import console, formats, limits
from jtfsim.errors import JtfsimError, one_line

EXIT_FAILED = 1


def _check_junit_target(path: Path, overwrite: bool) -> None:
    """A new file, or (with --overwrite) a report this command wrote; nothing else is replaced."""
    from jtfsim.checks import junit

    shown = one_line(str(path), 160)
    if path.is_symlink() or (path.exists() and not path.is_file()):
        raise JtfsimError(f"--junit {shown}: exists and is not a regular file; choose a new file name")
    if not path.parent.is_dir():
        raise JtfsimError(f"--junit {shown}: the directory {path.parent} does not exist")
    if path.exists():
        with open(path, "rb") as fh:
            head = fh.read(512)
        if not junit.written_by_check(head):
            raise JtfsimError(f"--junit {shown}: exists and was not written by jtfsim check; not replaced")
        if not overwrite:
            raise JtfsimError(f"--junit {shown}: exists (pass --overwrite to replace it)")


def check(args: argparse.Namespace) -> int:
    from jtfsim.checks import junit, runner, targets

    if args.workers is not None and args.workers < 1:
        raise JtfsimError(f"--workers {args.workers}: need at least 1")
    junit_path = None if args.junit is None else Path(args.junit)
    if junit_path is not None:
        _check_junit_target(junit_path, args.overwrite)
    found = targets.load_targets(args.paths, args.overrides, limits.Limits.of(args.allow_large))
    with console.working(args, f"checking {len(found)} scenario(s)"):
        outcomes = runner.check_all(found, args.workers)
    if junit_path is not None:
        formats.write_text_atomic(junit_path, junit.report(outcomes).decode("utf-8"))
    failed = [o for o in outcomes if not o.passed]
    if args.json:
        console.print_json(
            {
                "passed": len(outcomes) - len(failed),
                "failed": len(failed),
                "results": [o.to_json() for o in outcomes],
                "junit": None if junit_path is None else str(junit_path),
            }
        )
    elif not args.quiet:
        for o in outcomes:
            print(o.line())
    console.summary(
        args,
        f"{len(outcomes) - len(failed)} passed, {len(failed)} failed ({len(found)} scenario files)"
        + ("" if junit_path is None else f" -> {junit_path}"),
    )
    return EXIT_FAILED if failed else 0
