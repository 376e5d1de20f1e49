"""A second `jtfsim run` of an H-infinity scenario, in a new process, against a unity-gain run.

The first H-inf run designs Q and stores it in the disk cache; every later run, each in a
fresh interpreter as a user would start it, finds it there. Runs of the H-inf scenario and
of the unity one (same experiment, same duration, both stable) alternate, and the ratio of
their median (and of their minimum) wall-clock times is reported (the machine is shared:
only the ratio from one run of this script counts). The cache lives in a temporary directory, so the user's is
neither read nor changed.

    python benchmarks/cached_design_run.py [--repeats N] [--hinf SCENARIO] [--unity SCENARIO]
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

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
TARGET = 1.3


def timed_run(scenario: Path, out: Path, env: dict[str, str]) -> float:
    """Wall-clock seconds of `jtfsim run SCENARIO --out OUT` in a new process."""
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "jtfsim", "run", str(scenario), "--out", str(out), "--quiet"],
        env=env,
        check=True,
    )
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--hinf", type=Path, default=SCENARIOS / "dynamic_load_0.7_hinf.yaml")
    parser.add_argument("--unity", type=Path, default=SCENARIOS / "dynamic_load_0.7_unity.yaml")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="jtfsim-bench-") as tmp:
        work = Path(tmp)
        env = {**os.environ, "JTFSIM_CACHE_DIR": str(work / "cache")}
        env.pop("JTFSIM_NO_CACHE", None)
        first = timed_run(args.hinf, work / "first", env)
        print(f"first H-inf run (designs Q): {first:.2f} s")
        hinf, unity = [], []
        for i in range(args.repeats):
            unity.append(timed_run(args.unity, work / f"unity{i}", env))
            hinf.append(timed_run(args.hinf, work / f"hinf{i}", env))
        ratio = statistics.median(hinf) / statistics.median(unity)
        best = min(hinf) / min(unity)  # the least disturbed of each, on a shared machine
        print(
            f"unity runs:        median {statistics.median(unity):.2f} s  ({', '.join(f'{t:.2f}' for t in unity)})"
        )
        print(
            f"cached H-inf runs: median {statistics.median(hinf):.2f} s  ({', '.join(f'{t:.2f}' for t in hinf)})"
        )
        print(
            f"ratio cached H-inf / unity: {ratio:.2f} of medians, {best:.2f} of minima (target <= {TARGET})"
        )


if __name__ == "__main__":
    main()
