"""In-process H-infinity design of every shipped H-infinity scenario, against bare stepping of its model.

    python benchmarks/design_speed.py [--repeats 5]

For each shipped H-infinity scenario (scenarios/*hinf*.yaml, sweep files aside): the time of `jtfsim.hinf.design.synthesise` (no cache; the
modules already imported) against 60,000 bare `mj_step`s of the same model (6 s of physics
at the 0.1 ms step), interleaved and repeated in one process. Prints the best and the median
ratio; the target is design <= 3 x stepping. Nothing here is a test: the numbers depend on
the machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import mujoco

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from jtfsim import scenario  # noqa: E402
from jtfsim.hinf.design import synthesise  # noqa: E402
from jtfsim.plant import mjcf  # noqa: E402

STEPS = 60_000


def timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="interleaved repetitions (default 5)")
    args = parser.parse_args(argv)
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}")
    print(f"{'scenario':28s} {'design s':>9s} {'60k steps s':>12s} {'best ratio':>11s} {'median':>7s}")
    for path in sorted(p for p in (ROOT / "scenarios").glob("*hinf*.yaml") if not p.name.startswith("sweep")):
        scen = scenario.load(path)
        model = mjcf.build(scen).model
        data = mujoco.MjData(model)
        synthesise(scen)  # first call: lazy imports and one-off set-up, not design time
        designs, steps = [], []
        for _ in range(args.repeats):
            designs.append(timed(lambda scen=scen: synthesise(scen)))
            mujoco.mj_resetData(model, data)
            steps.append(timed(lambda model=model, data=data: mujoco.mj_step(model, data, STEPS)))
        ratios = [d / s for d, s in zip(designs, steps, strict=True)]
        print(
            f"{path.stem:28s} {min(designs):9.3f} {min(steps):12.3f} "
            f"{min(designs) / min(steps):11.2f} {statistics.median(ratios):7.2f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
