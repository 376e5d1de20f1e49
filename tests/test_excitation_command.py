"""jtfsim excitation: periods on the tick grid, rules in its own words, every refusal before the
signal is made and naming the user's path, one marked temporary file a later run cleans up."""

from __future__ import annotations

import errno
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import assert_one_error_line, run_cli, snapshot
from identify_helpers import SHIPPED

import jtfsim
from jtfsim.errors import JtfsimError
from jtfsim.identify import excitation as signal_module

RATE_HZ = 1000.0  # identification.yaml's controller.rate_hz, the default loop of `jtfsim excitation`
SHORT = ("--duration", "2")  # two periods of the default 1 s: the shortest accepted


@pytest.fixture
def small_signal(monkeypatch):
    """A few ticks stand for the signal: what these tests check is how it is written."""

    def small(scenario, spec, duration_s):
        return signal_module.Excitation(spec, np.arange(4) * 1e-3, np.zeros(4), 1.0, 150.0)

    monkeypatch.setattr(signal_module, "excitation", small)


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if the signal is made (a refusal must come before it)."""

    def made(*args, **kwargs):
        raise AssertionError("the excitation was computed before the refusal")

    monkeypatch.setattr(signal_module, "excitation", made)


def _nearest(period_s: float) -> str:
    # the two whole numbers of ticks around the period, independently of jtfsim's own formatting
    ticks = period_s * RATE_HZ
    return f"{math.floor(ticks) / RATE_HZ:.12g} s and {math.ceil(ticks) / RATE_HZ:.12g} s"


@pytest.mark.parametrize("period", [1.0005, 0.0025, 2.0001])
def test_a_period_off_the_tick_grid_is_refused_naming_the_nearest_valid_ones(tmp_path, no_work, period):
    code, _, err = run_cli("excitation", "--period", period, *SHORT, "--out", "sig.csv", cwd=tmp_path)
    assert_one_error_line(code, err, "--period", "whole number of ticks", _nearest(period))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("key", ["reference", "reference.terms.1"])
def test_a_scenario_multisine_off_the_tick_grid_is_refused_at_load(key):
    data = jtfsim.load_scenario(SHIPPED).to_dict()
    multisine = dict(data["reference"], period_s=1.0005)
    if key == "reference":
        data["reference"] = multisine
    else:
        data["reference"] = {"type": "sum", "terms": [{"type": "step", "amplitude": 0.0}, multisine]}
    with pytest.raises(JtfsimError, match=rf"{key}.period_s = 1.0005 s is 1000.5 control ticks.*1 s and 1.001 s"):
        jtfsim.scenario.from_dict(data)
    data["controller"]["rate_hz"] = 2000.0  # the same period is 2001 ticks at 2 kHz: accepted
    data["simulation"] = {"timestep_s": 1e-4}
    assert jtfsim.scenario.from_dict(data).reference is not None


@pytest.mark.parametrize(
    ("option", "value", "rule"),
    [("--rms", "1e-300", "greater than or equal to"), ("--rms", "1e300", "less than or equal to 1000")],
)
def test_a_value_out_of_range_names_the_option_and_the_rule(tmp_path, no_work, option, value, rule):
    code, _, err = run_cli("excitation", option, value, *SHORT, "--out", "sig.csv", cwd=tmp_path)
    line = assert_one_error_line(code, err, f"{option} ", rule)
    assert "http" not in line and "pydantic" not in line
    assert list(tmp_path.iterdir()) == []


def test_a_name_without_room_for_the_temporary_file_is_refused_first(tmp_path, no_work):
    name = "x" * 250 + ".csv"  # 254 bytes: fits the file system, not its temporary sibling
    code, _, err = run_cli("excitation", *SHORT, "--out", name, cwd=tmp_path)
    line = assert_one_error_line(code, err, "--out", "no room", "shorter name")
    assert ".tmp" not in line
    assert list(tmp_path.iterdir()) == []


def test_a_read_only_place_is_refused_first_naming_the_users_path(tmp_path, no_work, monkeypatch):
    read_only = tmp_path / "ro"
    read_only.mkdir()
    real_open, real_mkdir = os.open, os.mkdir

    def refuse(real):
        def call(path, *args, **kwargs):
            if Path(os.path.abspath(path)).parent == read_only:
                raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))
            return real(path, *args, **kwargs)

        return call

    monkeypatch.setattr(os, "open", refuse(real_open))
    monkeypatch.setattr(os, "mkdir", refuse(real_mkdir))
    code, _, err = run_cli("excitation", *SHORT, "--out", "ro/sig.csv", cwd=tmp_path)
    line = assert_one_error_line(code, err, "--out ro/sig.csv", "Read-only file system")
    assert ".tmp" not in line and ".jtfsim-probe" not in line
    assert list(read_only.iterdir()) == []


def test_a_full_disk_names_the_out_and_keeps_the_old_file(tmp_path, monkeypatch, small_signal):
    (tmp_path / "sig.csv").write_text("t,reference\n0,0\n")  # a signal it wrote before (its header)
    before = snapshot(tmp_path)

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(np, "savetxt", full)
    code, _, err = run_cli("excitation", *SHORT, "--out", "sig.csv", "--overwrite", cwd=tmp_path)
    assert_one_error_line(code, err, "--out sig.csv", "No space left on device", "nothing replaced")
    assert snapshot(tmp_path) == before  # the old signal byte for byte, no temporary file left


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", ""])
    proc.wait()
    return proc.pid


def test_a_killed_writers_temporary_files_are_removed_and_nothing_else(tmp_path, small_signal):
    dead = _dead_pid()
    left = tmp_path / f".sig.csv.{dead}-0123abcd.tmp"  # what a kill mid-write leaves: the header first
    left.write_text("t,reference\n0,0.001\n0.001,")
    empty = tmp_path / f".sig.csv.{dead}-4567abcd.tmp"  # killed before the header
    empty.write_text("")
    theirs = tmp_path / f".sig.csv.{dead}-89abcdef.tmp"  # the same name, another content: the user's
    theirs.write_text("my notes")
    alive = tmp_path / f".sig.csv.{os.getpid()}-deadbeef.tmp"  # a writer still at work: left alone
    alive.write_text("t,reference\n")
    other = tmp_path / f".other.csv.{dead}-0123abcd.tmp"  # another output's
    other.write_text("t,reference\n")
    code, _, err = run_cli("excitation", *SHORT, "--out", "sig.csv", cwd=tmp_path)
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["sig.csv", theirs.name, alive.name, other.name]
    )
    assert (tmp_path / "sig.csv").read_text().startswith("t,reference\n")
