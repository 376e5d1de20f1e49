"""A robot's throughput: its single run / bare `mj_step`, and its lockstep / bare `Batch`, on the same model.

    python benchmarks/robot_throughput.py [SCENARIO] [--lanes 8] [--threads 2] [--repeats 3] [--duration 1] [--single-only]

The scenario (default: the shipped Panda, H-infinity per joint, stable for its whole run) is
compiled once; its designs come from the cache. Both sides of each ratio advance the same
compiled model by the same physics steps in one process, interleaved and repeated, and the
best time of each is compared, on wall-clock time and on the process's CPU time (both threads
of a lockstep or Batch run summed), which a busy machine inflates far less (the machine is
shared: the ratio of one sitting is what counts). With numba installed (the `fast` extra) the
single run takes the compiled whole run (jtfsim.sim.compiled_tick); ``JTFSIM_PYTHON_EFFECTS=1``
measures the Python path instead:

- single run (jtfsim.sim.single.run) / bare mj_step(m, d, n) (target >= 0.7);
- lockstep (jtfsim.sim.lockstep.run_batch over `--lanes` copies) / bare Batch stepping of the
  same lanes, one call per control tick, no controller (target >= 0.8).

Each ratio is given on wall-clock time and on the process's CPU time (both threads summed),
which a busy machine inflates far less.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import mujoco
import mujoco.batch

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

# the same timing and bare stepping as the engines' ratios (this script's directory is on sys.path)
from engine_ratios import bare_single, timed  # noqa: E402

from jtfsim import assembly, scenario  # noqa: E402
from jtfsim.sim import batch_models, lockstep, single  # noqa: E402

DEFAULT = ROOT / "scenarios" / "robot_panda_hinf.yaml"
_VEL = mujoco.mjtStage.mjSTAGE_VEL.value


def bare_batch(compiled: assembly.Setup, lanes: int, n_ticks: int, threads: int) -> tuple[float, float]:
    mechanism = compiled.mechanism
    b = mujoco.batch.Batch(mechanism.model, lanes, nthread=threads, persistent=True)
    batch_models.per_simulation_models(b, [mechanism] * lanes)
    b.forward(stage=_VEL)
    steps = mechanism.steps_per_tick

    def run():
        for _ in range(n_ticks):
            b.step(nstep=steps)

    return timed(run)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(DEFAULT))
    parser.add_argument("--lanes", type=int, default=8)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--duration", type=float, default=1.0, help="seconds simulated (default 1)")
    parser.add_argument("--single-only", action="store_true", help="measure the single run only")
    args = parser.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the description's dropped meshes
        scen = scenario.load(args.scenario, [f"duration_s={args.duration}"])
    compiled = assembly.assemble(scen)
    probe = single.run(compiled)
    assert probe.metrics.final_time_s == scen.duration_s, "the benchmark's run must be stable for its whole length"
    steps = scen.n_ticks * compiled.mechanism.steps_per_tick
    names = ("single", "mj_step") if args.single_only else ("single", "mj_step", "lockstep", "Batch")
    best = {name: [float("inf"), float("inf")] for name in names}  # wall, CPU

    def keep(name, times):
        best[name] = [min(b, t) for b, t in zip(best[name], times, strict=True)]

    lockstep.run_batch([compiled] * 2, nthread=args.threads)  # warm: lazy imports, kernels
    for _ in range(args.repeats):
        keep("single", timed(lambda: single.run(compiled)))
        keep("mj_step", bare_single(compiled, steps))
        if not args.single_only:
            keep("lockstep", timed(lambda: lockstep.run_batch([compiled] * args.lanes, nthread=args.threads)))
            keep("Batch", bare_batch(compiled, args.lanes, scen.n_ticks, args.threads))
    print(f"scenario              {scen.name} ({scen.n_joints} joints, nv = {compiled.mechanism.model.nv})")
    print(f"physics steps         {steps} per run; {args.lanes} lanes on {args.threads} threads")
    for name in best:
        lanes = args.lanes if name in ("lockstep", "Batch") else 1
        print(f"{name:<21} {lanes * steps / best[name][0] / 1e6:.4f} M steps/s (wall)")
    pairs = [("single / mj_step", "mj_step", "single", 0.7)]
    if not args.single_only:
        pairs.append(("lockstep / Batch", "Batch", "lockstep", 0.8))
    for label, bare, engine, target in pairs:
        wall, cpu = (best[bare][c] / best[engine][c] for c in (0, 1))
        print(f"{label:<21} wall {wall:.3f}, CPU {cpu:.3f}  (target >= {target}, on the CPU ratio)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
