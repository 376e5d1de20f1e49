"""Both engines against bare MuJoCo stepping of the same models, in one sitting: eight ratios.

    python benchmarks/engine_ratios.py [--repeats 3] [--threads 2] [--single-s 2] [--lockstep-s 1]
                                       [--only link arm friction ripple] [--engines single lockstep]

Four families, each a shipped scenario: the one-joint link (`dynamic_load_0.7_unity`), the
two-link arm (`arm2_vertical_unity`, a chain), and the plant effects (`friction_unity`:
per-step Stribeck friction; `ripple_unity`: MuJoCo's native cogging and per-step ripple).
For each family:

- single run / bare `mj_step`: `jtfsim.sim.single.run` of the scenario cut to `--single-s`
  against `mj_step(m, d, n)` of the same compiled model from the same start state, the same
  number of physics steps, no controller (targets: 0.85 link, 0.75 arm, 0.8 effects);
- lockstep / bare `Batch`: `lockstep.run_batch` of 64 cases (the scenario on 32 load
  inertias, or 32 payload masses on the arm, x torque feedback {none, unity}), cut to
  `--lockstep-s`, against a persistent `mujoco.batch.Batch` of the same 64 models from the
  same start states, one `step(nstep=steps_per_tick)` per tick, no controller (targets:
  0.85 link, 0.8 arm, 0.8 effects).

Engine runs start from compiled setups (compilation is not timed). With numba installed (the
`fast` extra) the single runs take the compiled whole run (jtfsim.sim.compiled_tick);
``JTFSIM_PYTHON_EFFECTS=1`` measures the Python path instead. Every timing is
interleaved with its bare counterpart and repeated; a ratio is best bare / best engine (the
least disturbed of each), the median of the per-repeat ratios beside it; each is given on
wall-clock time and on the process's CPU time (both threads of a lockstep or Batch run
summed), which a busy machine inflates far less: on a loaded machine a wall-clock timing
mostly measures the scheduler. The machine's load average is printed before and after: only
ratios from one run of this script count.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import mujoco
import mujoco.batch
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from jtfsim import assembly  # noqa: E402
from jtfsim import scenario as sc  # noqa: E402
from jtfsim.sim import batch_models, lockstep, single  # noqa: E402

_VEL = mujoco.mjtStage.mjSTAGE_VEL.value
_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION
N_CASES = 64

# family: (scenario, the 32-value grid key, its values, single-run target, lockstep target)
FAMILIES = {
    "link": ("dynamic_load_0.7_unity", "plant.link.load_inertia", np.geomspace(0.1, 1.0, 32), 0.85, 0.85),
    "arm": ("arm2_vertical_unity", "mechanism.payload.mass", np.linspace(0.0, 2.0, 32), 0.75, 0.8),
    "friction": ("friction_unity", "plant.link.load_inertia", np.geomspace(0.1, 1.0, 32), 0.8, 0.8),
    "ripple": ("ripple_unity", "plant.link.load_inertia", np.geomspace(0.1, 1.0, 32), 0.8, 0.8),
}


def compiled(name: str, duration_s: float, overrides: dict | None = None) -> assembly.Setup:
    values = {"duration_s": duration_s, **(overrides or {})}
    return assembly.assemble(sc.load(ROOT / "scenarios" / f"{name}.yaml", [f"{k}={v}" for k, v in values.items()]))


def timed(fn) -> tuple[float, float]:
    """(wall-clock s, process CPU s) of fn()."""
    start, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - start, time.process_time() - cpu


def bare_single(s: assembly.Setup, n_steps: int) -> tuple[float, float]:
    """Seconds for n_steps of mj_step(m, d, n) on the setup's model from its start state."""
    m = s.mechanism.model
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, s.state, _INTEGRATION)
    return timed(lambda: mujoco.mj_step(m, d, n_steps))


def bare_batch(setups: list[assembly.Setup], n_ticks: int, threads: int) -> tuple[float, float]:
    """Seconds for the setups' models in one persistent Batch, one call per control tick."""
    models = [s.mechanism for s in setups]
    b = mujoco.batch.Batch(models[0].model, len(models), nthread=threads, persistent=True)
    batch_models.per_simulation_models(b, models)
    b.state[:] = np.stack([s.state for s in setups])
    b.forward(stage=_VEL)
    steps = models[0].steps_per_tick

    def run():
        for _ in range(n_ticks):
            b.step(nstep=steps)

    return timed(run)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="interleaved repetitions (default 3)")
    parser.add_argument("--threads", type=int, default=2, help="threads of the lockstep engine and of bare Batch")
    parser.add_argument("--single-s", type=float, default=2.0, help="seconds simulated by a single run")
    parser.add_argument("--lockstep-s", type=float, default=1.0, help="seconds simulated by each lockstep case")
    parser.add_argument("--only", nargs="*", choices=list(FAMILIES), help="families to measure (default all)")
    parser.add_argument("--engines", nargs="*", choices=["single", "lockstep"], help="engines to measure (default both)")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()
    rows = []
    engines = args.engines or ["single", "lockstep"]
    for family in args.only or list(FAMILIES):
        name, key, grid, single_target, lockstep_target = FAMILIES[family]
        one = compiled(name, args.single_s)
        probe = single.run(one)
        assert probe.metrics.final_time_s == args.single_s, f"{name} must run its full {args.single_s} s"
        n_steps = probe.timeseries["t"].size * one.mechanism.steps_per_tick
        if "lockstep" in engines:
            cases = [
                compiled(name, args.lockstep_s, {key: float(v), "controller.torque_feedback": fb})
                for v in grid
                for fb in ("none", "unity")
            ]
            n_ticks = round(args.lockstep_s * cases[0].scenario.controller.rate_hz)
            lockstep.run_batch(cases[:2], nthread=args.threads, keep_timeseries=False)  # warm: lazy imports, kernels
        t = {k: [] for k in ("bare mj_step", "single", "bare Batch", "lockstep")}
        for _ in range(args.repeats):
            if "single" in engines:
                t["bare mj_step"].append(bare_single(one, n_steps))
                t["single"].append(timed(lambda one=one: single.run(one)))
            if "lockstep" in engines:
                t["bare Batch"].append(bare_batch(cases, n_ticks, args.threads))
                t["lockstep"].append(
                    timed(lambda cases=cases: lockstep.run_batch(cases, nthread=args.threads, keep_timeseries=False))
                )
        measured = [("single", "bare mj_step", single_target, n_steps)] if "single" in engines else []
        if "lockstep" in engines:
            measured.append(("lockstep", "bare Batch", lockstep_target, n_ticks * cases[0].mechanism.steps_per_tick * N_CASES))
        for engine, bare, target, steps in measured:
            ratios = []
            for clock in (0, 1):  # wall, CPU
                b, e = [x[clock] for x in t[bare]], [x[clock] for x in t[engine]]
                ratios += [min(b) / min(e), statistics.median(x / y for x, y in zip(b, e, strict=True))]
            wall_bare, wall_engine = min(x[0] for x in t[bare]), min(x[0] for x in t[engine])
            rows.append((family, engine, bare, steps / wall_bare / 1e6, steps / wall_engine / 1e6, *ratios, target))
        print(f"{family} done", file=sys.stderr, flush=True)
    load_after = os.getloadavg()
    print(f"machine: {os.cpu_count()} CPUs; threads {args.threads}; {args.repeats} repeats; "
          f"single runs {args.single_s:g} s, lockstep {N_CASES} cases x {args.lockstep_s:g} s; "
          f"JTFSIM_PYTHON_EFFECTS={os.environ.get('JTFSIM_PYTHON_EFFECTS', '')!r}")
    print(f"{'':9s} {'':24s} {'M steps/s (wall)':>17s} {'wall ratio':>15s} {'CPU ratio':>15s}")
    print(f"{'family':9s} {'engine / bare':24s} {'bare':>8s} {'engine':>8s} {'best':>7s} {'median':>7s} "
          f"{'best':>7s} {'median':>7s}  target (on the best CPU ratio)")
    for family, engine, bare, bare_rate, rate, wall, wall_median, cpu, cpu_median, target in rows:
        verdict = "meets" if cpu >= target else "misses"
        print(f"{family:9s} {engine + ' / ' + bare:24s} {bare_rate:8.3f} {rate:8.3f} {wall:7.3f} {wall_median:7.3f} "
              f"{cpu:7.3f} {cpu_median:7.3f}  >= {target} ({verdict})")
    print("load average (1, 5, 15 min) before: {:.2f} {:.2f} {:.2f}, after: {:.2f} {:.2f} {:.2f}".format(
        *load_before, *load_after))
    return 0


if __name__ == "__main__":
    sys.exit(main())
