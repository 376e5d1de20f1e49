"""Results that live in a notebook: tables with a time index and units, figures returned, inline HTML.

Every run here is a fraction of a second long; figures are drawn on matplotlib's Agg canvas
(a `Figure` built without pyplot), so no display is needed.
"""

from __future__ import annotations

import base64
import math
import re
import sys

import matplotlib
import numpy as np
import pytest
import yaml
from matplotlib.figure import Figure

import jtfsim
from jtfsim.sim.result import RunResult

RATE_HZ = 1000.0  # the default controller.rate_hz: the log's time step is its period
UNITS = {"t": "s", "reference": "rad", "theta": "rad", "theta_link": "rad", "tau_s": "N m", "u": "N m"}


@pytest.fixture(scope="module")
def run() -> RunResult:
    return jtfsim.simulate({"duration_s": 0.2})


@pytest.fixture(scope="module")
def arm_run() -> RunResult:
    return jtfsim.simulate(jtfsim.load_scenario("arm2_horizontal_none").with_values({"duration_s": 0.05}))


def _png(uri: str) -> bytes:
    return base64.b64decode(uri.removeprefix("data:image/png;base64,"))


def _inline_images(html: str) -> list[bytes]:
    return [_png(uri) for uri in re.findall(r'src="(data:image/png;base64,[^"]+)"', html)]


# time series as tables


def test_to_pandas_has_a_time_index_and_units(run):
    df = run.to_pandas()
    ticks = len(run["t"])
    assert df.index.name == "t"
    np.testing.assert_allclose(df.index.to_numpy(), np.arange(ticks) / RATE_HZ, rtol=0, atol=1e-12)
    assert "t" not in df.columns and list(df.columns) == [c for c in run.timeseries if c != "t"]
    np.testing.assert_array_equal(df["theta"].to_numpy(), run["theta"])
    for column, unit in UNITS.items():
        assert df.attrs["units"][column] == unit
    assert df.attrs["verdict"] == run.metrics.verdict


def test_an_arms_table_has_a_column_per_joint_and_an_xarray_joint_dimension(arm_run):
    df = arm_run.to_pandas()
    for joint in (1, 2):
        assert {f"theta_{joint}", f"tau_s_{joint}", f"u_{joint}"} <= set(df.columns)
        assert df.attrs["units"][f"tau_s_{joint}"] == "N m" and df.attrs["units"][f"theta_{joint}"] == "rad"
    ds = arm_run.to_xarray()
    assert ds["theta"].dims == ("t", "joint") and list(ds["joint"].values) == [1, 2]
    np.testing.assert_array_equal(ds["theta"].sel(joint=2).values, arm_run["theta_2"])


def test_to_xarray_has_units_on_every_variable(run):
    ds = run.to_xarray()
    assert ds["t"].attrs["units"] == "s" and ds["theta"].dims == ("t",)
    for name, unit in UNITS.items():
        assert ds[name].attrs["units"] == unit
    np.testing.assert_array_equal(ds["tau_s"].values, run["tau_s"])
    assert ds.attrs["verdict"] == run.metrics.verdict


def test_to_xarray_without_xarray_names_the_extra_in_one_line(run, monkeypatch):
    monkeypatch.setitem(sys.modules, "xarray", None)  # import xarray now raises ImportError
    with pytest.raises(jtfsim.JtfsimError) as err:
        run.to_xarray()
    assert "\n" not in str(err.value) and ".[data]" in str(err.value)


# figures returned, never shown


def test_plot_returns_the_runs_figure_without_touching_pyplot(run):
    backend = matplotlib.get_backend()
    fig = run.plot()
    assert isinstance(fig, Figure) and matplotlib.get_backend() == backend
    error, motor, sensor = fig.axes[:3]
    # the tracking error drawn is r - theta in mrad, over the log's time
    (line,) = error.get_lines()
    np.testing.assert_allclose(line.get_ydata(), 1e3 * (run["reference"] - run["theta"]))
    np.testing.assert_allclose(line.get_xdata(), run["t"])
    assert any(np.array_equal(ln.get_ydata(), run["tau_s"]) for ln in sensor.get_lines())
    assert any(np.array_equal(ln.get_ydata(), run["u"]) for ln in motor.get_lines())


def test_an_arms_plot_has_a_column_per_joint(arm_run):
    fig = arm_run.plot()
    errors = [ax for ax in fig.axes if "joint" in ax.get_title()]
    assert [ax.get_title().split(", ")[1] for ax in errors] == ["joint 1", "joint 2"]
    np.testing.assert_allclose(errors[1].get_lines()[0].get_ydata(), 1e3 * (arm_run["reference_2"] - arm_run["theta_2"]))


# inline HTML: a small table and the key figure


def test_a_runs_html_shows_its_metrics_and_its_figure(run):
    html = run._repr_html_()
    assert "<table>" in html and run.metrics.verdict in html
    assert f"{run.metrics.rms_error_rad:.4g}" in html
    (png,) = _inline_images(html)
    assert png.startswith(b"\x89PNG\r\n\x1a\n")


def _small_figure(*_args) -> Figure:
    fig = Figure(figsize=(1, 1))
    fig.subplots().plot([0, 1])
    return fig


def test_design_and_analysis_html_hold_their_numbers_and_one_figure(monkeypatch):
    # the tables here; the figures themselves (3 s each) in the two slow tests below
    monkeypatch.setattr(jtfsim.Design, "plot", _small_figure)
    d = jtfsim.design_q("ramp_disturbance_hinf")
    html = d._repr_html_()
    assert f"{d.gamma:.4g}" in html and f"{d.achieved_norm:.4g}" in html and f"<td>{d.order}</td>" in html
    assert len(_inline_images(html)) == 1
    from jtfsim.api.linear import Analysis

    monkeypatch.setattr(Analysis, "plot", _small_figure)
    report = jtfsim.analyze(UNITY, inertia_range=(0.5, 2.0), grid_points=8)
    assert isinstance(report, dict) and report["stable"] is True
    (transition,) = report["critical_load_inertia"]
    # docs/model.md §3: unity gain loses the loop at about 1.04 kg m^2
    assert transition["load_inertia"] == pytest.approx(1.04, abs=0.01)
    html = report._repr_html_()
    assert f"becomes unstable at {transition['load_inertia']:.4g} kg m²" in html and len(_inline_images(html)) == 1
    margins = report["pid_margins"]
    assert f"{margins['phase_margin_deg']:.4g}" in html


UNITY = {"controller": {"torque_feedback": "unity"}}


@pytest.mark.slow
def test_a_designs_html_shows_its_sensitivity_figure():
    d = jtfsim.design_q("ramp_disturbance_hinf")
    (png,) = _inline_images(d._repr_html_())
    assert png.startswith(b"\x89PNG")
    labels = {ln.get_label() for ax in d.plot().axes for ln in ax.get_lines()}
    assert {"no JTF", "unity JTF", "H$_\\infty$ JTF"} <= labels  # beside none and unity


@pytest.mark.slow
def test_an_analysis_draws_its_boundary():
    report = jtfsim.analyze(UNITY, inertia_range=(0.5, 2.0), grid_points=8)
    (ax,) = report.plot().axes
    marked = [ln.get_xdata()[0] for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert marked == [t["load_inertia"] for t in report["critical_load_inertia"]]
    assert len(_inline_images(report._repr_html_())) == 1


def test_a_sweeps_plot_and_html(tmp_path):
    spec = {
        "base": "dynamic_load_0.7_unity",
        "set": {"duration_s": 0.3},
        "grid": {"plant.link.load_inertia": [0.5, 1.5]},
        "boundaries": {"enabled": False},
    }
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(spec))
    result = jtfsim.run_sweep(str(path), tmp_path / "out", progress=False)
    fig = result.plot()
    assert isinstance(fig, Figure)
    drawn = {round(float(x), 6) for ax in fig.axes for ln in ax.get_lines() for x in np.ravel(ln.get_xdata())}
    drawn |= {round(float(x), 6) for ax in fig.axes for c in ax.collections for x, _ in c.get_offsets()}
    assert {0.5, 1.5} <= drawn
    assert isinstance(result.plot("error_vs_inertia"), Figure)
    with pytest.raises(jtfsim.JtfsimError, match="kind"):
        result.plot("bode")
    html = result._repr_html_()
    assert "<table>" in html and len(_inline_images(html)) == 1


# estimates as python-control objects


def test_an_estimate_is_a_frequency_response_data_with_named_signals():
    import control

    rate = 1000.0
    x = np.random.default_rng(1).standard_normal(16000)
    y = 0.5 * np.concatenate([[0.0], x[:-1]])  # half the input, one tick late: 0.5 e^{-j w T}
    frd = jtfsim.estimate_frequency_response(x, y, rate).to_frd("tau_s", "theta")
    assert isinstance(frd, control.FrequencyResponseData)
    assert (frd.input_labels, frd.output_labels) == (["tau_s"], ["theta"])
    w = frd.omega
    expected = 0.5 * np.exp(-1j * w / rate)
    # the Welch estimate of an exact linear relation agrees to the bias of the one-tick shift
    # across segment edges, about 1e-3 here; 1e-2 leaves a margin of ten
    np.testing.assert_allclose(frd.frdata[0, 0], expected, atol=1e-2)
    assert w[0] == pytest.approx(2 * math.pi * 1.0)  # 1 s segments: bins every 1 Hz, 0 Hz left out
