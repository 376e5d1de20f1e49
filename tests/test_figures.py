"""Paper-ready figures: every figure command writes vector files on request, every Bode plot has
a phase axis, one notation everywhere; Fig. 8 and Fig. 4 show what the runs show."""

import re
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS

from jtfsim import plots
from jtfsim.errors import JtfsimError
from jtfsim.plots import reproduction
from jtfsim.plots import sweep as sweep_plots
from jtfsim.plots.sweep import AXIS

# spellings the figures used before one notation was chosen; none may appear in any figure
FORBIDDEN = ("H-infinity", "H-inf", "Hinf", "Lambda", "kg m^2", "|chi|", "tau_s", "S_t [", "×10")
PHASE = "phase [°]"


def jtfsim(*args, cwd):
    return subprocess.run([sys.executable, "-m", "jtfsim", *args], cwd=cwd, capture_output=True, text=True)


def svg_text(path) -> str:
    """The text of an SVG written with text kept as text (svg.fonttype none), spaces removed:
    mathtext writes each glyph on its own, so only the order of the glyphs is kept."""
    return re.sub(r"\s", "", re.sub(r"<[^>]+>", "", path.read_text()))


def check_vector_files(out, stems, bode):
    for stem in stems:
        pdf, svg = out / f"{stem}.pdf", out / f"{stem}.svg"
        assert pdf.read_bytes().startswith(b"%PDF"), stem
        text = svg_text(svg)
        assert not (out / f"{stem}.png").exists(), stem  # only the formats asked for
        found = [word for word in FORBIDDEN if word.replace(" ", "") in text]
        assert found == [], (stem, found)
        assert (PHASE.replace(" ", "") in text) == (stem in bode), stem
    return {stem: svg_text(out / f"{stem}.svg") for stem in stems}


FORMAT = ["--figure-format", "pdf,svg", "--dpi", "100"]


@pytest.mark.slow  # about 4-5 s (the default run's five minutes)
def test_run_figures(tmp_path):
    proc = jtfsim(
        "run",
        str(SCENARIOS / "dynamic_load_1.9_unity.yaml"),
        "--out",
        "run",
        "--set",
        "duration_s=0.3",
        *FORMAT,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    text = check_vector_files(tmp_path / "run", ["tracking_error", "torques"], bode=set())
    assert "torquelimit±150Nm" in text["torques"]  # the ±150 N m lines, labelled


@pytest.mark.slow  # about 10 s (the default run's budget)
def test_design_figures(tmp_path):
    proc = jtfsim(
        "design", str(SCENARIOS / "dynamic_load_0.7_hinf.yaml"), "--out", "d", *FORMAT, cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    stems = ["weights", "sensitivity", "load"]
    text = check_vector_files(tmp_path / "d", stems, bode=set(stems))
    assert "∞" in text["sensitivity"] and "Λ" in text["load"] and "χ" in text["sensitivity"]


@pytest.mark.slow  # about 10 s (the default run's budget)
def test_analyze_figures(tmp_path):
    args = ["--out", "a", "--inertia-range", "0.5", "2", "--grid-points", "8", *FORMAT]
    proc = jtfsim("analyze", str(SCENARIOS / "dynamic_load_0.7_unity.yaml"), *args, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    stems = ["loop_bode", "poles", "stability_vs_inertia", "sensitivity"]
    text = check_vector_files(tmp_path / "a", stems, bode={"loop_bode", "sensitivity"})
    assert "gainmargin" in text["loop_bode"] and "phasemargin" in text["loop_bode"]
    assert (tmp_path / "a" / "analysis.json").is_file() and (tmp_path / "a" / "scenario.yaml").is_file()


@pytest.mark.slow  # about 4-5 s (the default run's five minutes)
def test_sweep_figures_show_the_sampled_parameter_as_an_axis(tmp_path):
    base = SCENARIOS / "dynamic_load_0.7_unity.yaml"
    (tmp_path / "base.yaml").write_text(base.read_text())
    sweep = {
        "base": "base.yaml",
        "set": {"duration_s": 0.3},
        "grid": {"plant.link.load_inertia": [0.3, 0.7], "controller.torque_feedback": ["none", "unity"]},
        "monte_carlo": {"samples": 3, "seed": 1, "uniform": {"plant.sensor.stiffness": [1.5e5, 2.5e5]}},
        "boundaries": {"enabled": False},
    }
    (tmp_path / "sweep.yaml").write_text(yaml.safe_dump(sweep))
    proc = jtfsim("sweep", "sweep.yaml", "--out", "s", "--workers", "1", *FORMAT, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    text = check_vector_files(tmp_path / "s", ["stability_map", "error_vs_inertia"], bode=set())
    # one panel per feedback type with the sampled stiffness as its y-axis, not one row per sample
    assert text["stability_map"].count("sensorstiffness") == 2
    assert "stiffness=" not in text["stability_map"]
    # no boundary was searched, so no title or legend names one
    assert "boundary" not in text["stability_map"] and "boundary" not in text["error_vs_inertia"]


def test_sweep_figures_label_groups_by_integers_beyond_float_range():
    # a seed may be any integer a user writes; the rows of invalid cases keep it as written
    huge = 10**400
    rows = [
        {"seed": seed, AXIS: x, "stable": None, "rms_error_rad": None}
        for seed in (huge, 0)
        for x in (0.3, 1.5)
    ]
    fig = sweep_plots.stability_map(rows, {}, swept=["seed", AXIS])
    names = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert names == ["seed=1.000e+400", "seed=0"]


def test_figure_options_refuse_unknown_formats():
    assert plots.FigureOptions.parse("svg, PDF").formats == ("svg", "pdf")
    with pytest.raises(JtfsimError, match="--figure-format"):
        plots.FigureOptions.parse("png,gif")
    with pytest.raises(JtfsimError, match="--dpi"):
        plots.FigureOptions.parse("png", 0)


def _sine_run(amplitude_mrad: float, duration_s: float = 2.0, grow: float = 0.0):
    t = np.arange(0, duration_s, 1e-3)
    error = 1e-3 * amplitude_mrad * np.sin(2 * np.pi * 5 * t) * np.exp(grow * t)
    return {"t": t, "reference": error, "theta": np.zeros_like(t)}


def test_fig8_one_scale_per_row_unstable_clipped_rms_in_every_panel():
    runs = {
        (0.7, "none"): _sine_run(2.0),
        (0.7, "unity"): _sine_run(0.5),
        (0.7, "hinf"): _sine_run(0.5),
        (1.9, "none"): _sine_run(3.0),
        (1.9, "unity"): _sine_run(0.5, grow=4.0),  # grows to about 1.5 rad
        (1.9, "hinf"): _sine_run(0.5),
    }
    verdicts = {k: "stable" for k in runs} | {(1.9, "unity"): "unstable"}
    fig = reproduction.fig8_dynamic_errors(runs, verdicts)
    axes = np.array(fig.axes).reshape(2, 3)
    for row, largest_stable in zip(axes, (2.0, 3.0), strict=True):
        limits = {ax.get_ylim() for ax in row}
        assert len(limits) == 1  # one scale per row
        # the scale fits the row's largest stable error (a 5 Hz sine sampled at 1 kHz reaches its peak)
        assert limits.pop()[1] == pytest.approx(reproduction.CLIP_MARGIN * largest_stable, rel=1e-3)
    for ax, (key, ts) in zip(
        axes.ravel(),
        sorted(runs.items(), key=lambda kv: (kv[0][0], "none unity hinf".index(kv[0][1]))),
        strict=True,
    ):
        texts = [t.get_text() for t in ax.texts]
        rms = [t for t in texts if t.startswith("RMS ")]
        assert len(rms) == 1, key
        if key != (1.9, "unity"):
            # closed form: a sine of amplitude A has RMS A / sqrt(2) over whole periods
            amplitude = 1e3 * np.max(np.abs(ts["reference"]))
            # (printed to 3 significant figures: within half a unit of the last)
            assert float(rms[0].split()[1]) == pytest.approx(amplitude / np.sqrt(2), rel=4e-3), key
    clipped = [t.get_text() for t in axes[1][1].texts if t.get_text().startswith("clipped")]
    assert len(clipped) == 1 and not any(t.get_text().startswith("clipped") for t in axes[0][1].texts)


def _flat_estimate(rate_hz=1000.0):
    f = np.arange(1.0, rate_hz / 2 + 1)
    return SimpleNamespace(
        frequency_hz=f, response=np.ones_like(f, complex), coherence=np.ones_like(f), sample_rate_hz=rate_hz
    )


def test_fig4_draws_estimates_below_the_aliasing_band_and_smooth_models():
    est = _flat_estimate()
    grid = np.geomspace(0.2, 499.0, 600)
    model = (grid, np.ones_like(grid, complex))
    bound_f = np.logspace(0, np.log10(400), 50)
    fig = reproduction.fig4_uncertainty_and_load(
        est, est.response, bound_f, np.ones_like(bound_f), 0.9, {0.7: (est, model)}
    )
    lam = fig.axes[1]
    estimate_line = next(line for line in lam.lines if line.get_label().startswith("estimate"))
    model_line = next(line for line in lam.lines if line.get_label().startswith("model"))
    x, y = estimate_line.get_xdata(), np.asarray(estimate_line.get_ydata(), float)
    drawn = x[np.isfinite(y)]
    # coherence is perfect everywhere: only the aliasing band (above 0.6 of Nyquist) is left out
    assert drawn.max() == pytest.approx(reproduction.ESTIMATE_BAND_FRACTION * 500.0)
    assert drawn.min() == 1.0
    # the model is drawn on its own log grid: many points below 2 Hz where the estimate has one
    assert np.sum(np.asarray(model_line.get_xdata()) < 2.0) > 50


def test_one_mathtext_cache_per_process_parses_a_label_once_and_draws_the_same_pixels(monkeypatch):
    import io

    import matplotlib
    from matplotlib import mathtext
    from matplotlib.figure import Figure

    import jtfsim.plots  # noqa: F401  (installs the shared cache)

    shared = mathtext.MathTextParser._parse_cached
    assert getattr(shared, "_jtfsim_shared", False)

    def draw(fmt: str = "png") -> bytes:
        fig = Figure(figsize=(3, 2))
        ax = fig.subplots()
        ax.plot([1, 2], [1, 100])
        ax.set_yscale("log")
        ax.set_xlabel(r"$\tau_s / \theta_r^{\,test\ only}$")  # a label no other test draws
        buf = io.BytesIO()
        with matplotlib.rc_context({"svg.hashsalt": "jtfsim"}):  # SVG ids otherwise random
            fig.savefig(buf, format=fmt, dpi=40, metadata={"Date": None} if fmt == "svg" else None)
        return buf.getvalue()

    first, vector = draw(), draw("svg")  # the raster and the vector backends parse apart
    misses = shared.cache_info().misses
    second = draw()
    assert shared.cache_info().misses == misses  # the second figure (a new renderer) parsed nothing
    assert second == first
    # matplotlib's own cache (one per renderer) draws the same bytes
    monkeypatch.setattr(mathtext.MathTextParser, "_parse_cached", shared.original)
    assert draw() == first and draw("svg") == vector
