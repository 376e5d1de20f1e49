"""What identifying the slowest mode (the verdict's estimate) costs beside the run it judges.

For each scenario, one single-engine run, then the metrics recomputed from its time series
with and without the slowest-mode identification (`Monitor._slowest`), best of N each, in
CPU seconds (the machine is shared: the ratio is what counts, not absolute times).

    python benchmarks/verdict_cost.py [--repeats N]
"""

from __future__ import annotations

import argparse
import time

import jtfsim
from jtfsim.sim.monitor import Monitor

NOISE = {"disturbance": {"type": "noise", "rms": 5.0, "bandwidth_hz": 100}}
CASES = {
    "unity 0.7, 12 s noise": ("dynamic_load_0.7_unity", {"duration_s": 12, **NOISE}),
    "hinf 1.9, 10 s sine": ("dynamic_load_1.9_hinf", {"duration_s": 10}),
    "ramp hinf, 20 s noise": ("ramp_disturbance_hinf", {}),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    print("| run | run [s CPU] | identification [ms CPU] | share |\n|---|---|---|---|")
    for name, (base, values) in CASES.items():
        s = jtfsim.load_scenario(base).with_values(values)
        runs, identify = [], []
        for _ in range(args.repeats):
            start = time.process_time()
            result = jtfsim.simulate(s)
            runs.append(time.process_time() - start)
            monitor = Monitor.for_scenario(result.scenario)
            ts = result.timeseries
            start = time.process_time()
            span = monitor._span(ts["u"], (ts["reference"], ts["disturbance"]))
            monitor._slowest(ts["t"], ts["reference"] - ts["theta"], ts["tau_s"], span)
            identify.append(time.process_time() - start)
        print(f"| {name} | {min(runs):.3f} | {1000 * min(identify):.1f} | {min(identify) / min(runs):.1%} |")


if __name__ == "__main__":
    main()
