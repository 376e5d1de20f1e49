"""Single-run throughput of `simulate.run` as a fraction of bare `mj_step` on the same model.

Both sides advance the same compiled model by the same number of physics steps in
one process, interleaved and repeated, and the best of each is compared (the
machine is shared: the ratio from one run is what counts, not absolute times).

    python benchmarks/single_run_throughput.py [SCENARIO] [--repeats N]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import mujoco

from jtfsim import model, scenario, simulate
from jtfsim.feedback import torque_filter

DEFAULT = Path(__file__).resolve().parent.parent / "scenarios" / "dynamic_load_0.7_unity.yaml"


def bare_steps(jm: model.JointModel, n_steps: int) -> float:
    """Seconds for n_steps of plain mj_step, no controller."""
    d = mujoco.MjData(jm.model)
    start = time.perf_counter()
    mujoco.mj_step(jm.model, d, n_steps)
    return time.perf_counter() - start


def controlled_run(scen: scenario.Scenario, jm: model.JointModel, q) -> tuple[float, int]:
    """Seconds for one simulate.run and the physics steps it took."""
    start = time.perf_counter()
    result = simulate.run(scen, q=q, jm=jm)
    elapsed = time.perf_counter() - start
    return elapsed, result.timeseries["t"].size * jm.steps_per_tick


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(DEFAULT))
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    scen = scenario.load(args.scenario)
    jm = model.build(scen)
    q = torque_filter(scen)
    best_run, best_bare, steps = float("inf"), float("inf"), 0
    for _ in range(args.repeats):
        elapsed, steps = controlled_run(scen, jm, q)
        best_run = min(best_run, elapsed)
        best_bare = min(best_bare, bare_steps(jm, steps))
    print(f"scenario            {scen.name}")
    print(f"physics steps       {steps}")
    print(f"bare mj_step        {steps / best_bare / 1e6:.3f} M steps/s")
    print(f"simulate.run        {steps / best_run / 1e6:.3f} M steps/s")
    print(f"ratio               {best_bare / best_run:.3f}")


if __name__ == "__main__":
    main()
