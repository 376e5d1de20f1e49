"""Cold start of the command line: `jtfsim run --no-plots` of a 1 s unity scenario against bare imports.

    python benchmarks/startup.py [--repeats 9]

Each repetition starts fresh interpreters, interleaved: `python -c "import mujoco, numpy"`,
`python -m jtfsim run SCENARIO --no-plots` and the same run with its figures, the scenario being
scenarios/dynamic_load_0.7_unity.yaml cut to 1 s. Prints the median wall time of each, the
ratio of the run without figures to the bare imports (target <= 2.5) and the figures' share
of the run with them. Nothing here is a test: the numbers depend on the machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "dynamic_load_0.7_unity.yaml"


def wall(command: list[str], cwd: Path) -> float:
    """Seconds for a fresh process to run `command` to the end (output discarded)."""
    start = time.perf_counter()
    subprocess.run(command, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9, help="interleaved repetitions (default 9)")
    args = parser.parse_args(argv)
    python = sys.executable
    run = [python, "-m", "jtfsim", "run", str(SCENARIO), "--set", "duration_s=1.0"]
    times: dict[str, list[float]] = {"import mujoco, numpy": [], "run --no-plots": [], "run with figures": []}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for i in range(args.repeats):
            times["import mujoco, numpy"].append(wall([python, "-c", "import mujoco, numpy"], work))
            times["run --no-plots"].append(wall([*run, "--no-plots", "--out", f"bare{i}"], work))
            times["run with figures"].append(wall([*run, "--out", f"plots{i}"], work))
    median = {k: statistics.median(v) for k, v in times.items()}
    print(
        f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}; {args.repeats} repetitions"
    )
    for name, value in median.items():
        print(f"{name:22s} median {value:6.3f} s   (min {min(times[name]):.3f})")
    ratios = [r / b for r, b in zip(times["run --no-plots"], times["import mujoco, numpy"], strict=True)]
    share = [(p - r) / p for p, r in zip(times["run with figures"], times["run --no-plots"], strict=True)]
    print(f"run --no-plots / bare imports: median {statistics.median(ratios):.2f} (target <= 2.5)")
    print(f"figures' share of the run with figures: median {100 * statistics.median(share):.0f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
