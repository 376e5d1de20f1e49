"""One look for every figure: rcParams, one colour per torque-feedback type, the notation.

Figures are built inside `styled()` (an `rc_context`: the user's own rcParams and backend are
left alone). Text uses mathtext throughout, so a symbol reads the same in every command's
figures: H$_\\infty$, $\\Lambda$, $\\chi$, $\\tau_s$, kg m$^2$.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
from matplotlib import rc_context, ticker

from jtfsim.scenario import Hinf, Scenario

RC: dict[str, Any] = {
    "font.family": "serif",
    "font.serif": ["STIXGeneral", "DejaVu Serif"],
    "mathtext.fontset": "stix",
    "font.size": 9.0,
    "axes.titlesize": 9.0,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "lines.linewidth": 1.1,
    "axes.linewidth": 0.6,
    "grid.linewidth": 0.4,
    "grid.alpha": 0.35,
    "axes.grid": True,
    "axes.grid.which": "both",
    "legend.frameon": False,
    "axes.formatter.use_mathtext": True,
    "axes.formatter.useoffset": False,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.02,
    # text stays text: searchable and editable in vector files
    "svg.fonttype": "none",
    "pdf.fonttype": 42,
    "ps.fonttype": 42,
}

# one colour per torque-feedback type, in every figure (colour-blind safe: Okabe-Ito)
COLOURS = {"none": "#4D4D4D", "unity": "#E69F00", "hinf": "#0072B2", "other": "#009E73"}
LABELS = {"none": "no JTF", "unity": "unity JTF", "hinf": "H$_\\infty$ JTF", "other": "JTF"}
# the same names as plain Unicode, for text outside matplotlib (video overlays)
PLAIN_LABELS = {"none": "no JTF", "unity": "unity JTF", "hinf": "H∞ JTF", "other": "JTF"}

HINF = "H$_\\infty$"
KG_M2 = "kg m$^2$"
TAU_S = "$\\tau_s$"
LAMBDA = "$\\Lambda$"
CHI = "$\\chi$"

WIDTH_IN = 7.0  # a two-column figure; single-column panels are half of it
PHASE_LABEL = "phase [°]"
FREQUENCY_LABEL = "frequency [Hz]"


def plain(text: object) -> str:
    """Text shown as written (matplotlib reads $...$ as mathtext, and a bad formula fails the save)."""
    return str(text).replace("$", r"\$")


def styled(build: Callable[..., Any]) -> Callable[..., Any]:
    """Decorator: build the figure(s) under the house rcParams."""

    @functools.wraps(build)
    def wrapper(*args, **kwargs):
        with rc_context(RC):
            return build(*args, **kwargs)

    return wrapper


@contextlib.contextmanager
def style() -> Iterator[None]:
    """The house rcParams for a block (for code that builds figures without `styled`)."""
    with rc_context(RC):
        yield


def feedback_kind(spec: Any) -> str:
    """'none', 'unity', 'hinf' or 'other' for a torque_feedback value (typed or as text/JSON)."""
    if isinstance(spec, Hinf) or (isinstance(spec, dict) and "hinf" in spec):
        return "hinf"
    if isinstance(spec, str):
        text = spec.strip()
        if text in ("none", "unity"):
            return text
        return "hinf" if "hinf" in text else "other"
    return "other"  # a gain, a transfer function


def scenario_kind(scenario: Scenario) -> str:
    """feedback_kind of a scenario's torque feedback."""
    return feedback_kind(scenario.controller.torque_feedback)


def colour(kind: str) -> str:
    """The colour of a torque-feedback type."""
    return COLOURS.get(kind, COLOURS["other"])


def db(x) -> np.ndarray:
    """20 log10 |x| (-inf at exactly zero, without a warning)."""
    with np.errstate(divide="ignore"):
        return 20 * np.log10(np.abs(x))


def phase_deg(x) -> np.ndarray:
    """Unwrapped phase in degrees (NaN stays NaN and does not break the unwrapping elsewhere)."""
    x = np.asarray(x, complex)
    out = np.full(x.shape, np.nan)
    ok = np.isfinite(x) & (x != 0)
    out[ok] = np.degrees(np.unwrap(np.angle(x[ok])))
    return out


def bode_axes(fig, spec=None, magnitude_label: str = "magnitude [dB]"):
    """(magnitude, phase) axes sharing a log-frequency axis, phase below; `spec`: a subplot spec."""
    grid = (spec.subgridspec if spec is not None else fig.add_gridspec)(
        2, 1, height_ratios=(3, 2), hspace=0.08
    )
    mag = fig.add_subplot(grid[0])
    ph = fig.add_subplot(grid[1], sharex=mag)
    mag.set_xscale("log")
    mag.set_ylabel(magnitude_label)
    ph.set_ylabel(PHASE_LABEL)
    ph.set_xlabel(FREQUENCY_LABEL)
    mag.tick_params(labelbottom=False)
    ph.yaxis.set_major_locator(ticker.MaxNLocator(nbins=5, steps=[1, 1.5, 3, 4.5, 9, 10]))
    return mag, ph


def readable_log_axis(axis) -> None:
    """Log ticks written as plain numbers (0.1, 2, 50), at 1, 2, 5 x 10^n over up to three decades."""
    low, high = sorted(axis.get_view_interval())
    decades = np.log10(high / low) if low > 0 and high > low else 99.0
    subs = (1.0, 2.0, 5.0) if decades <= 3 else (1.0,)
    axis.set_major_locator(ticker.LogLocator(base=10, subs=subs))
    axis.set_major_formatter(ticker.FuncFormatter(_plain))
    axis.set_minor_locator(ticker.LogLocator(base=10, subs=np.arange(2, 10) * 1.0))
    axis.set_minor_formatter(ticker.NullFormatter())


def _plain(value: float, _pos=None) -> str:
    return f"{value:g}"


def finish(fig) -> None:
    """Readable ticks on every log axis of a finished figure (plotting calls reset locators)."""
    for ax in fig.axes:
        for axis, scale in ((ax.xaxis, ax.get_xscale()), (ax.yaxis, ax.get_yscale())):
            if scale == "log":
                readable_log_axis(axis)


def scale_for(axis, values) -> None:
    """Log scale with readable ticks when the positive values span a decade or more, else linear."""
    v = np.asarray([x for x in values if x is not None and np.isfinite(x) and x > 0], float)
    if v.size and v.max() / v.min() >= 10:
        (axis.axes.set_xscale if axis is axis.axes.xaxis else axis.axes.set_yscale)("log")
        readable_log_axis(axis)
    else:
        axis.set_major_formatter(ticker.ScalarFormatter(useOffset=False))


def legend_outside(ax, **kwargs) -> None:
    """The legend to the right of the axes, clear of the data."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kwargs)


def legend_above(ax, ncol: int = 3, **kwargs) -> None:
    """The legend in one band above the axes, clear of the data."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.02), ncol=ncol, borderaxespad=0.0, **kwargs)


def figure_legend(fig, axes, ncol: int = 3) -> None:
    """One legend for several axes, below the figure, clear of every panel (constrained layout)."""
    seen: dict[str, object] = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(label, handle)
    if seen:
        fig.legend(list(seen.values()), list(seen), loc="outside lower center", ncol=ncol)
