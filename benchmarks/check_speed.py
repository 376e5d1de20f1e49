"""`jtfsim check scenarios/` against running the same scenarios one `jtfsim run` at a time.

    python benchmarks/check_speed.py [--repeats 3] [--workers N]

Each repetition, interleaved: one `jtfsim check scenarios/` (every shipped scenario with an
expect: section, in lockstep, linear loops and designs included) and then, for the same
files, one fresh `jtfsim run FILE --no-plots` after the other. Prints the wall and CPU time of
each (medians, CPU of the processes started), their ratio (target <= 0.6 on two cores) and
the load average before and after. Designs come from the design cache, warmed by a first
untimed check. Nothing here is a test: the numbers depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def timed(commands: list[list[str]], cwd: Path) -> tuple[float, float]:
    """(wall s, CPU s) of running `commands` one after the other, each a fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    for command in commands:
        subprocess.run(command, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return time.perf_counter() - start, cpu


def main(argv: list[str] | None = None) -> int:
    from jtfsim.checks.targets import scenario_files

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="interleaved repetitions (default 3)")
    parser.add_argument("--workers", type=int, help="passed to jtfsim check --workers")
    args = parser.parse_args(argv)
    jtfsim = [sys.executable, "-m", "jtfsim"]
    files = scenario_files(ROOT / "scenarios")
    check = [*jtfsim, "check", str(ROOT / "scenarios"), "-q"] + ([] if args.workers is None else ["--workers", str(args.workers)])
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as scratch:
        out = Path(scratch)
        subprocess.run(check, cwd=out, stdout=subprocess.DEVNULL, check=False)  # warms the design cache
        runs = [[*jtfsim, "run", str(f), "--no-plots", "-q", "--overwrite", "--out", str(out / f.stem)] for f in files]
        checked, one_by_one = [], []
        for _ in range(args.repeats):
            checked.append(timed([check], out))
            one_by_one.append(timed(runs, out))
    load_after = os.getloadavg()
    wall_check, cpu_check = (statistics.median(x) for x in zip(*checked, strict=True))
    wall_runs, cpu_runs = (statistics.median(x) for x in zip(*one_by_one, strict=True))
    print(f"{len(files)} scenario files; medians of {args.repeats}")
    print(f"jtfsim check scenarios/: {wall_check:.1f} s wall, {cpu_check:.1f} s CPU")
    print(f"one jtfsim run at a time: {wall_runs:.1f} s wall, {cpu_runs:.1f} s CPU")
    print(f"ratio: {wall_check / wall_runs:.2f} wall, {cpu_check / cpu_runs:.2f} CPU (target <= 0.6)")
    print("load average (1, 5, 15 min) before: {:.2f} {:.2f} {:.2f}, after: {:.2f} {:.2f} {:.2f}".format(*load_before, *load_after))
    return 0


if __name__ == "__main__":
    sys.exit(main())
