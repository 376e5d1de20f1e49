"""jtfsim datasheet: one PDF page whose numbers are those of jtfsim analyze and jtfsim design."""

from __future__ import annotations

import errno
import json
import os

import numpy as np
import pypdf
import pytest
from cli_helpers import assert_one_error_line, run_cli, strict_json
from conftest import SCENARIOS

from jtfsim.plots.datasheet import number

SHEET = SCENARIOS / "dynamic_load_0.7_hinf.yaml"
GRID = ("--grid-points", "12")  # the same grid for both commands; fewer points than the default, to stay quick


def _json(*args):
    code, stdout, stderr = run_cli(*args, "--json")
    assert code == 0, stderr
    return json.loads(stdout)


@pytest.fixture(scope="module")
def sheet(tmp_path_factory):
    out = tmp_path_factory.mktemp("sheet") / "out"
    code, _, stderr = run_cli("datasheet", SHEET, "--out", out, *GRID)
    assert code == 0, stderr
    return out


def test_datasheet_numbers_are_analyzes_and_designs(sheet):
    data = strict_json(sheet / "datasheet.json")
    for law, value in (("none", "none"), ("unity", "unity"), ("hinf", None)):
        sets = () if value is None else ("--set", f"controller.torque_feedback={value}")
        assert data["analysis"][law] == _json("analyze", SHEET, *GRID, *sets), law
    assert data["design"] == _json("design", SHEET)


def test_datasheet_is_one_pdf_page_showing_those_numbers(sheet):
    reader = pypdf.PdfReader(sheet / "datasheet.pdf")
    assert len(reader.pages) == 1
    text = reader.pages[0].extract_text()
    data = strict_json(sheet / "datasheet.json")
    margins = data["analysis"]["none"]["pid_margins"]
    shown = [
        number(data["design"]["gamma"]),
        number(data["design"]["achieved_norm"]),
        number(margins["gain_margin_db"]),
        number(margins["phase_margin_deg"]),
        number(margins["crossover_hz"]),
        *(f"{data['analysis'][law]['max_pole_magnitude']:.6f}" for law in ("none", "unity", "hinf")),
        *(number(t["load_inertia"]) for law in ("none", "unity", "hinf") for t in data["analysis"][law]["critical_load_inertia"]),
        number(data["torque_bandwidth"]["locked_output_hz"]),
    ]
    missing = [s for s in shown if s not in text]
    assert missing == []
    assert (sheet / "datasheet.png").stat().st_size > 0


def test_torque_bandwidth_locked_against_the_closed_form():
    # output locked, actuator ideal and no hold: tau_s/u = k(s)/(J_r s^2 + (b + c_s) s + k_s); the sampled,
    # delayed, lagged joint must come out below that mechanical bound and above the actuator's own corner
    import jtfsim
    from jtfsim.datasheet.numbers import LOCKED, torque_bandwidth_hz

    s = jtfsim.load_scenario(SHEET)
    f = np.geomspace(1, 2000, 200000)
    w = 2j * np.pi * f
    p = s.plant
    mech = np.abs((p.sensor.damping * w + p.sensor.stiffness) / (p.rotor.inertia * w**2 + (p.rotor.damping + p.sensor.damping) * w + p.sensor.stiffness))
    mech_bw = f[np.nonzero(mech < 1 / np.sqrt(2))[0][0]]
    found = torque_bandwidth_hz(s, LOCKED * p.rotor.inertia)
    assert found < mech_bw
    # with the lag tau_a = 1.5 ms (corner 106 Hz) the resonance peak still carries it well above the corner
    assert found > 1 / (2 * np.pi * s.actuator.time_constant_s)


def test_datasheet_bad_input_writes_nothing(tmp_path):
    code, _, stderr = run_cli("datasheet", SHEET, "--out", tmp_path / "o", "--inertia-range", "2", "1")
    assert_one_error_line(code, stderr, "--inertia-range 2 1")
    assert not (tmp_path / "o").exists()


class _FullDisk:
    """A PDF writer's file that takes `room` bytes, then fails as a full disk does (ENOSPC)."""

    def __init__(self, fh, room: int):
        self._fh, self._room = fh, room

    def write(self, data):
        self._room -= len(data)
        if self._room < 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return self._fh.write(data)

    def __getattr__(self, name):
        return getattr(self._fh, name)


@pytest.fixture
def full_disk_in_pdf(monkeypatch):
    """The disk fills while matplotlib writes a PDF's first stream (its clean-up then fails too)."""
    from matplotlib.backends import backend_pdf

    opened = backend_pdf.PdfFile.__init__

    def init(self, *args, **kwargs):
        opened(self, *args, **kwargs)
        self.fh = _FullDisk(self.fh, 1000)

    monkeypatch.setattr(backend_pdf.PdfFile, "__init__", init)


def test_a_full_disk_in_the_pdf_names_the_output_and_keeps_the_old_result(tmp_path, full_disk_in_pdf):
    import matplotlib.pyplot as plt

    from jtfsim import outputs, plots
    from jtfsim.errors import JtfsimError
    from jtfsim.formats import FigureOptions

    with outputs.output_directory(tmp_path / "out", kind="datasheet") as stage:
        (stage / "datasheet.json").write_text("{}")
    before = (tmp_path / "out" / "datasheet.json").read_bytes()
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    with pytest.raises(JtfsimError, match=r"^--out .*out: results could not be written \(No space left on device\); nothing replaced$"):
        with outputs.output_directory(tmp_path / "out", kind="datasheet", overwrite=True) as stage:
            plots.save(fig, stage / "datasheet", FigureOptions(("pdf",), 72))
    plt.close(fig)
    assert (tmp_path / "out" / "datasheet.json").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging directory left


@pytest.mark.slow  # a second datasheet (about 10 s); the test above covers the same path
def test_datasheet_on_a_full_disk_exits_2_naming_out(sheet, tmp_path, full_disk_in_pdf):
    import shutil

    from cli_helpers import snapshot

    shutil.copytree(sheet, tmp_path / "old")
    before = snapshot(tmp_path)
    code, _, stderr = run_cli("datasheet", SHEET, "--out", tmp_path / "old", *GRID, "--overwrite")
    assert_one_error_line(code, stderr, f"--out {tmp_path / 'old'}", "No space left on device")
    assert snapshot(tmp_path) == before
