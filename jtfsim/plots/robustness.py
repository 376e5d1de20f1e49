"""The fraction of redrawn joints in which each claim holds."""

from __future__ import annotations

from matplotlib.figure import Figure

from jtfsim.plots.style import WIDTH_IN, styled


@styled
def claim_fractions(fractions: dict[str, float]) -> Figure:
    """Bar chart: per claim, the fraction of parameter sets in which it holds."""
    fig = Figure(figsize=(WIDTH_IN / 2, 2.6), layout="constrained")
    ax = fig.add_subplot()
    names = list(fractions)
    ax.bar(range(len(names)), [100 * fractions[n] for n in names], color="#0072B2")
    ax.set_xticks(range(len(names)), [f"({n})" for n in names])
    ax.set_ylim(0, 105)
    ax.set_ylabel("parameter sets where it holds [%]")
    ax.set_title("claims over redrawn joints")
    return fig
