"""How fast and how lean jtfsim refuses oversized or hostile input: time and peak memory per refusal.

Each probe runs in a fresh process: the time to import the command line, the time `main()`
takes to refuse (exit 2), the whole process's wall time, and its peak resident memory.

    python benchmarks/refusals.py
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
BASE = ROOT / "scenarios" / "dynamic_load_0.7_unity.yaml"
HINF = ROOT / "scenarios" / "ramp_disturbance_hinf.yaml"

CHILD = """
import json, resource, sys, time
start = time.perf_counter()
from jtfsim import cli
imported = time.perf_counter()
code = cli.main(sys.argv[1:])
done = time.perf_counter()
print(json.dumps({"code": code, "import_s": imported - start, "refuse_s": done - imported,
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}), file=sys.stderr)
"""


def alias_bomb(levels: int = 9, width: int = 9) -> str:
    """9 levels of 9 aliases: 9^9 nodes once expanded."""
    lines = ["a0: &a0 [" + ", ".join(["x"] * width) + "]"]
    for i in range(1, levels + 1):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]")
    return "\n".join(lines) + "\nname: *a9\n"


def probes(work: Path) -> dict[str, list[str]]:
    (work / "bomb.yaml").write_text(alias_bomb())
    # a file just under the size limit that is one long flat list: refused by its node count
    (work / "long.yaml").write_text("extra: [" + ",".join(["1"] * (1024 * 1024 - 8)) + "]\n")
    (work / "base.yaml").write_text(BASE.read_text())
    grid = {
        "plant.link.load_inertia": {"start": 0.1, "stop": 2.0, "num": 1000},
        "actuator.delay_s": {"start": 0.0001, "stop": 0.001, "num": 1000},
    }
    (work / "million.yaml").write_text(yaml.safe_dump({"base": "base.yaml", "grid": grid}))
    return {
        "sweep of 1e6 cases": ["sweep", str(work / "million.yaml"), "--out", str(work / "sweep")],
        "duration_s: 1e9": ["run", str(BASE), "--set", "duration_s=1e9", "--out", str(work / "run")],
        "--grid-points 1e8": ["analyze", str(BASE), "--grid-points", "1e8"],
        "alias bomb": ["run", str(work / "bomb.yaml"), "--out", str(work / "bomb")],
        "2 MiB flat YAML list": ["run", str(work / "long.yaml"), "--out", str(work / "long")],
        "NaN weight": [
            "design",
            str(HINF),
            "--set",
            "controller.torque_feedback.hinf.w1={num: [.nan], den: [1, 1]}",
        ],
    }


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        print(
            f"{'probe':22} {'exit':>4} {'refuse s':>9} {'import s':>9} {'process s':>10} {'peak MB':>8}  message"
        )
        for name, args in probes(work).items():
            start = time.perf_counter()
            proc = subprocess.run(
                [sys.executable, "-c", CHILD, *args], capture_output=True, text=True, cwd=work
            )
            wall = time.perf_counter() - start
            *messages, stats = proc.stderr.strip().splitlines()
            m = json.loads(stats)
            line = messages[0] if messages else ""
            print(
                f"{name:22} {m['code']:>4} {m['refuse_s']:>9.3f} {m['import_s']:>9.2f} {wall:>10.2f} "
                f"{m['peak_mb']:>8.0f}  {line[:90]}{'...' if len(line) > 90 else ''} ({len(messages)} line)"
            )


if __name__ == "__main__":
    main()
