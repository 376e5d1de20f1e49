"""Compare two source trees of jtfsim bit for bit: 2 s runs, metrics, sampled-loop poles, the quick reproduction.

    python scripts/engine_equivalence.py run --old TREE --new TREE --work DIR [--old-python PY] [--new-python PY]
    python scripts/engine_equivalence.py capture --tree TREE --out DIR     (one tree; run with its interpreter)
    python scripts/engine_equivalence.py compare OLD_DIR NEW_DIR

`capture` imports jtfsim from TREE (not the installed one) and, through the public API only
(`load_scenario`, `simulate`, `linearize`: the calls both old and new trees have), runs every
scenario file in TREE/scenarios (sweep files aside) cut to 2 s and stores its time series,
metrics, resolved-scenario digest and, for a one-joint scenario, the poles of `linearize`
(DIR/NAME.npz, DIR/NAME.json). H-infinity filters are designed afresh into a design cache of
its own under DIR. `run` captures both trees one after the other (never in parallel: the
reproductions are CPU-heavy), runs ``jtfsim reproduce --quick --no-cache`` in each and
compares: every array with `np.array_equal` (NaN equal to NaN), every metric and the
reproduction's summary.json key by key, the report line by line. docs/engine-equivalence.md
reads its output.

Each tree needs an interpreter of its own with that tree installed editable (its ``models/``
and ``scenarios/`` are mapped into the package by the install), e.g. for an older commit::

    git worktree add --detach /tmp/old COMMIT
    python -m venv --system-site-packages /tmp/old-venv && /tmp/old-venv/bin/pip install --no-deps -e /tmp/old
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

DURATION_S = 2.0


def _plain(value):
    """A metric as JSON-comparable data: floats by repr (exact), dataclasses and tuples opened."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float | np.floating):
        return repr(float(value))
    if isinstance(value, np.integer | np.bool_):
        return value.item()
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()]
    return value if value is None or isinstance(value, bool | int | str) else repr(value)


def capture(tree: Path, out: Path) -> None:
    sys.path.insert(0, str(tree))
    os.environ["JTFSIM_CACHE_DIR"] = str(out / "design-cache")  # designs afresh, nothing outside `out`
    from importlib import resources

    import jtfsim

    for package in (jtfsim.__file__, resources.files("jtfsim.models")):  # models/ is mapped in by the install
        if not Path(str(package)).resolve().is_relative_to(tree.resolve()):
            raise SystemExit(f"{package} is not in {tree}: give the interpreter of an editable install of that tree")
    out.mkdir(parents=True, exist_ok=True)
    for path in sorted((tree / "scenarios").glob("*.yaml")):
        if path.stem.startswith("sweep"):
            continue
        try:
            scenario = jtfsim.load_scenario(path)
        except jtfsim.JtfsimError as err:  # a file the tree's schema refuses: recorded, not fatal
            (out / f"{path.stem}.json").write_text(json.dumps({"error": str(err)}))
            continue
        short = scenario.with_values({"duration_s": DURATION_S})
        result = jtfsim.simulate(short)
        arrays = {f"ts_{name}": np.asarray(v) for name, v in result.timeseries.items()}
        one_joint = "mechanism" not in scenario.to_dict() or scenario.to_dict()["mechanism"].get("type") == "link"
        one_joint = one_joint and "arm" not in scenario.to_dict()
        if one_joint:
            arrays["poles"] = np.sort_complex(np.linalg.eigvals(jtfsim.linearize(short).A))
        record = {
            "digest": scenario.digest(),
            "one_joint": one_joint,
            "metrics": _plain(result.metrics),
            "joint_metrics": _plain(getattr(result, "joint_metrics", None)),
        }
        np.savez(out / f"{path.stem}.npz", **arrays)
        (out / f"{path.stem}.json").write_text(json.dumps(record, indent=1, sort_keys=True))
        print(path.stem, "captured", flush=True)


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    scale = max(float(np.nanmax(np.abs(a))) if a.size else 0.0, 1e-300)
    return float(np.nanmax(np.abs(a - b))) / scale if a.size else 0.0


def compare_runs(old: Path, new: Path) -> list[str]:
    """One line per scenario in both: identical, or what differs (and by how much)."""
    lines = []
    for f in sorted(old.glob("*.json")):
        if not (new / f.name).exists():
            lines.append(f"{f.stem}: only in the old tree")
            continue
        a, b = json.loads(f.read_text()), json.loads((new / f.name).read_text())
        if "error" in a or "error" in b:
            lines.append(f"{f.stem}: refused ({a.get('error') or b.get('error')})")
            continue
        za, zb = np.load(old / f"{f.stem}.npz"), np.load(new / f"{f.stem}.npz")
        notes, same = [], 0
        for key in sorted(set(za.files) | set(zb.files)):
            if key not in zb.files or key not in za.files:
                notes.append(f"{key} {'dropped' if key not in zb.files else 'added'}")
            elif za[key].shape != zb[key].shape:
                notes.append(f"{key} shape {za[key].shape} -> {zb[key].shape}")
            elif not np.array_equal(za[key], zb[key], equal_nan=True):
                notes.append(f"{key} differs (max rel {_relative(za[key], zb[key]):.1e})")
            else:
                same += 1
        for key in ("digest", "metrics", "joint_metrics"):
            if a[key] != b[key]:
                changed = _changed_keys(a[key], b[key])
                notes.append(f"{key} differs: {', '.join(changed[:8]) or 'value'}")
        lines.append(f"{f.stem}: {'identical' if not notes else '; '.join(notes)} ({same} arrays equal)")
    return lines


def _changed_keys(a, b, prefix="") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{prefix}{k} {'added' if k not in a else 'dropped'}")
            elif a[k] != b[k]:
                out += _changed_keys(a[k], b[k], f"{prefix}{k}.")
        return out
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [x for i, (u, v) in enumerate(zip(a, b, strict=True)) for x in _changed_keys(u, v, f"{prefix}{i}.")]
    return [f"{prefix.rstrip('.')}: {a!r} -> {b!r}"]


def compare_reproductions(old: Path, new: Path) -> list[str]:
    a, b = json.loads((old / "summary.json").read_text()), json.loads((new / "summary.json").read_text())
    lines = [f"summary.json: {c}" for c in _changed_keys(a, b)] or ["summary.json: identical"]
    ra, rb = (old / "report.md").read_text().splitlines(), (new / "report.md").read_text().splitlines()
    diff = [d for d in difflib.unified_diff(ra, rb, lineterm="", n=0) if d[:1] in "+-" and d[:3] not in ("+++", "---")]
    lines.append(f"report.md: {len(diff)} changed lines" if diff else "report.md: identical")
    lines += [f"  {d}" for d in diff]
    for written in sorted([*old.glob("*.csv"), *old.glob("scenarios/*.yaml")]):
        other = new / written.relative_to(old)
        same = other.exists() and written.read_bytes() == other.read_bytes()
        lines.append(f"{written.relative_to(old)}: {'identical' if same else 'differs'}")
    return lines


def _run_tree(python: str, tree: Path, work: Path, label: str) -> None:
    env = {**os.environ, "PYTHONPATH": str(tree), "JTFSIM_CACHE_DIR": str(work / f"{label}-cache")}
    here = Path(__file__).resolve()
    subprocess.run([python, str(here), "capture", "--tree", str(tree), "--out", str(work / f"{label}-runs")], check=True, env=env, cwd=tree)
    subprocess.run(
        [python, "-m", "jtfsim", "reproduce", "--quick", "--no-cache", "-q", "--out", str(work / f"{label}-reproduce")],
        check=True, env=env, cwd=work,
    )  # fmt: skip


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="mode", required=True)
    run = sub.add_parser("run")
    run.add_argument("--old", type=Path, required=True)
    run.add_argument("--new", type=Path, required=True)
    run.add_argument("--old-python", default=sys.executable)
    run.add_argument("--new-python", default=sys.executable)
    run.add_argument("--work", type=Path, required=True)
    one = sub.add_parser("capture")
    one.add_argument("--tree", type=Path, required=True)
    one.add_argument("--out", type=Path, required=True)
    cmp = sub.add_parser("compare")
    cmp.add_argument("old", type=Path)
    cmp.add_argument("new", type=Path)
    args = parser.parse_args(argv)
    if args.mode == "capture":
        capture(args.tree, args.out)
        return 0
    work = args.work if args.mode == "run" else None
    if args.mode == "run":
        if work.exists() and any(work.iterdir()):
            parser.error(f"--work {work} is not empty: give a new directory")
        work.mkdir(parents=True, exist_ok=True)
        _run_tree(args.old_python, args.old, work, "old")  # one after the other: CPU-heavy
        _run_tree(args.new_python, args.new, work, "new")
        old_runs, new_runs = work / "old-runs", work / "new-runs"
        old_rep, new_rep = work / "old-reproduce", work / "new-reproduce"
    else:
        old_runs, new_runs, old_rep, new_rep = args.old, args.new, None, None
    lines = compare_runs(old_runs, new_runs)
    if old_rep is not None:
        lines += compare_reproductions(old_rep, new_rep)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
