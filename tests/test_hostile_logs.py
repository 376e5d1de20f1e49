"""Hostile identification logs and special files as inputs: each refused in one line (exit 2,
naming the file, nothing written) before its data is read, or read with its columns intact."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import warnings
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import assert_one_error_line, run_cli
from conftest import ROOT
from hostile_logs import CASES, EPOCH, build, expected, good_columns

from jtfsim.identify.logs import parse_columns, read_log


def _within(seconds: float, call):
    """The result of call(), which must return within `seconds` (a FIFO must not hang it)."""
    found = {}
    thread = threading.Thread(target=lambda: found.setdefault("value", call()), daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), "hung on a special file"
    return found["value"]


def _written(fmt: str, hostility: str) -> dict[str, np.ndarray]:
    """The columns the builder wrote for a good log (independent of the reader)."""
    return good_columns(t0=EPOCH if hostility == "epoch" else 0.0)


@pytest.mark.parametrize("fmt, hostility, fragment", CASES, ids=[f"{f}-{h}" for f, h, _ in CASES])
def test_a_hostile_log_is_refused_in_one_line_or_read_intact(tmp_path, fmt, hostility, fragment):
    path = build(tmp_path, fmt, hostility)
    want = expected(fmt, hostility, fragment)
    if want == "ok":
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no resampling: the stamps are uniform to their resolution
            log = read_log(path)
        cols = _written(fmt, hostility)
        for key in ("u", "theta", "tau_s"):
            np.testing.assert_array_equal(getattr(log, key), cols[key])
        # the step from the span: 1e-3 s to the 1e-6 identify demands (measured 1e-7 at 1.7e9 s,
        # where each stamp is off by up to half of float64's 2.4e-7 s)
        assert log.dt == pytest.approx(1e-3, rel=1e-6)
        return
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("identify", path, "--out", out)
    assert_one_error_line(code, stderr, str(path), want)
    assert stdout == "" and not out.exists()


def test_epoch_stamps_give_the_control_period_where_their_median_step_does_not(tmp_path):
    # the step the old reader took: the median of float64 steps quantised at 1.7e9 s
    t = good_columns(t0=EPOCH)["t"]
    assert abs(np.median(np.diff(t)) / 1e-3 - 1) > 1e-6  # 7.2e-5 off: identify refuses that
    log = read_log(build(tmp_path, "npz", "epoch"))
    assert abs(log.dt / 1e-3 - 1) < 1e-6


@pytest.mark.parametrize("special", ["fifo", "/dev/zero", "/dev/stdin", "link-to-fifo", "run-directory"])
def test_a_special_file_as_log_is_not_a_regular_file(tmp_path, special):
    log = tmp_path / "log.csv"
    if special == "fifo":
        os.mkfifo(log)
    elif special == "link-to-fifo":
        os.mkfifo(tmp_path / "fifo")
        log.symlink_to(tmp_path / "fifo")
    elif special == "run-directory":
        log = tmp_path / "run"
        log.mkdir()
        os.mkfifo(log / "timeseries.npz")  # a run directory whose table is a FIFO
    else:
        log = Path(special)
    code, _, err = _within(20, lambda: run_cli("identify", log, "--out", tmp_path / "out"))
    assert_one_error_line(code, err, str(log), "not a regular file")
    assert not (tmp_path / "out").exists()


# one command per way a scenario file is read (design and analyze read it as run does, after a
# costlier import: the fuzz profile's special inputs cover them)
SCENARIO_INPUTS = {
    "run": lambda s: ["run", s, "--out", "o"],
    "datasheet": lambda s: ["datasheet", s, "--out", "o"],
    "excitation --scenario": lambda s: ["excitation", "--scenario", s, "--out", "o.csv"],
    "identify --scenario": lambda s: ["identify", "log.npz", "--scenario", s, "--out", "o"],
    "sweep": lambda s: ["sweep", s, "--out", "o"],
}


@pytest.mark.parametrize("command", list(SCENARIO_INPUTS))
@pytest.mark.parametrize("special", ["fifo", "/dev/zero"])
def test_a_special_file_as_any_scenario_or_sweep_input_is_refused_at_once(tmp_path, command, special):
    (tmp_path / "log.npz").write_bytes((build(tmp_path, "npz", "epoch")).read_bytes())
    path = tmp_path / "s.yaml"
    os.mkfifo(path) if special == "fifo" else path.symlink_to(special)
    code, _, err = _within(20, lambda: run_cli(*SCENARIO_INPUTS[command]("s.yaml"), cwd=tmp_path))
    assert_one_error_line(code, err, "s.yaml", "not a regular file")
    assert not any(p.name.startswith("o") for p in tmp_path.iterdir())


@pytest.mark.parametrize("special", ["fifo", "/dev/zero"])
def test_a_special_file_as_a_sweeps_base_is_refused_at_once(tmp_path, special):
    (tmp_path / "sw.yaml").write_text(json.dumps({"base": "b.yaml", "grid": {"seed": [1]}}))
    os.mkfifo(tmp_path / "b.yaml") if special == "fifo" else (tmp_path / "b.yaml").symlink_to(special)
    code, _, err = _within(20, lambda: run_cli("sweep", "sw.yaml", "--out", "o", cwd=tmp_path))
    assert_one_error_line(code, err, "b.yaml")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "mapping, fragment",
    [
        ("u=theta", "column 'theta' would be both u and theta"),
        ("u=tau_s,tau_s=u", None),  # a swap is two roles, two columns: read
        ("u=a,u=b", "u is given twice ('a' and 'b')"),
        ("theta=x,theta=x", "theta is given twice"),
        ("reference=u", "column 'u' would be both u and reference"),
    ],
)
def test_one_column_in_two_roles_or_a_role_given_twice_is_refused(tmp_path, mapping, fragment):
    path = build(tmp_path, "csv", "bom")
    if fragment is None:
        log = read_log(path, parse_columns(mapping))
        cols = good_columns()
        np.testing.assert_array_equal(log.u, cols["tau_s"])
        np.testing.assert_array_equal(log.tau_s, cols["u"])
        return
    code, _, err = run_cli("identify", path, "--columns", mapping, "--out", tmp_path / "out")
    assert_one_error_line(code, err, "--columns", fragment)


def test_an_optional_column_whose_name_is_mapped_to_another_role_drops_out(tmp_path):
    cols = good_columns()
    path = tmp_path / "log.csv"
    header = "t,reference,theta,tau_s"  # the command logged under the name "reference"
    body = np.column_stack([cols[k] for k in ("t", "u", "theta", "tau_s")])
    np.savetxt(path, body, delimiter=",", header=header, comments="", fmt="%.17g")
    log = read_log(path, parse_columns("u=reference"))
    np.testing.assert_array_equal(log.u, cols["u"])
    assert log.reference is None


# -- peak memory of every refused log (the bombs built for real) -------------------------------

# the peak of this process's own memory map (VmHWM): ru_maxrss would carry over the forking
# pytest process's peak, which Linux keeps across fork and exec
CHILD = """
import json, sys
from jtfsim import cli
code = cli.main(sys.argv[1:])
status = open("/proc/self/status").read()
peak_kb = int(next(line for line in status.splitlines() if line.startswith("VmHWM:")).split()[1])
print(json.dumps({"code": code, "peak_mb": peak_kb / 1024}))
"""
MEMORY_MB = 300  # the target for any refused log
HEAVY = [
    ("csv", "header-bytes"),
    ("npz", "bytes"),
    ("npz", "directory"),
    ("mat", "inflated"),
    ("parquet", "footer"),
    ("mat", "variables"),
    ("npz", "unused-members"),
    ("mat", "unused-members"),
    ("parquet", "unused-members"),
    ("npz", "wrong-dtype-void"),
    ("mat", "wrong-dtype-cell"),
    ("parquet", "wrong-dtype-string"),
]


def peak_memory(tmp_path: Path, fmt: str, hostility: str, size: str) -> tuple[int, float, str]:
    """(exit status, peak resident MB, stderr) of `jtfsim identify` on the built log, in a fresh process."""
    path = build(tmp_path, fmt, hostility, size)
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, "identify", str(path), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )
    report = json.loads(proc.stdout.splitlines()[-1])
    return report["code"], report["peak_mb"], proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize(
    "fmt, hostility",
    HEAVY + [(f, h) for f, h, _ in CASES if (f, h) not in HEAVY],
    ids=[f"{f}-{h}" for f, h in HEAVY + [(f, h) for f, h, _ in CASES if (f, h) not in HEAVY]],
)
def test_the_peak_memory_of_every_hostile_log_is_bounded(tmp_path, fmt, hostility):
    heavy = (fmt, hostility) in HEAVY
    code, peak, err = peak_memory(tmp_path, fmt, hostility, "large" if heavy else "small")
    print(f"\npeak {fmt} {hostility} ({'large' if heavy else 'small'}): {peak:.0f} MB, exit {code}: {err.strip()}")
    assert code == 2 and peak < MEMORY_MB, (peak, err)

