"""The bracket halving both boundary experiments share, on runs whose verdict is a known threshold
(the engine stands in: a run's verdict is stable below x0, or above it)."""

import math
from types import SimpleNamespace

import pytest

from jtfsim.experiments.bisection import Bracket, halve
from jtfsim.sim import lockstep

TOL = 0.005


def threshold_runs(monkeypatch, verdict):
    """The engine's batches answered by `verdict(bracket, x)`: True, False or None (undetermined)."""
    batches = []

    def run_batch(setups, keep_timeseries):
        batches.append(len(setups))
        out = []
        for b, x in setups:
            stable = verdict(b, x)
            out.append(SimpleNamespace(metrics=SimpleNamespace(
                stable=stable, verdict={True: "stable", False: "unstable", None: "undetermined"}[stable])))
        return out

    monkeypatch.setattr(lockstep, "run_batch", run_batch)
    return batches


def setup(b, x):
    return (b, x)


def halvings(lo, hi, tol):
    """Geometric halving takes the square root of the bracket's ratio: the rounds until it is tol wide."""
    return math.ceil(math.log2(math.log(hi / lo) / math.log(1 + tol)))


@pytest.mark.parametrize("directed", [False, True])
def test_every_bracket_closes_on_its_threshold_in_lockstep_rounds(monkeypatch, directed):
    # one boundary where the loop becomes unstable (stable below 1.03), one where it becomes stable (2.0)
    x0 = {"a": 1.03, "b": 2.0}
    batches = threshold_runs(monkeypatch, lambda b, x: (x < x0[b.law]) == (b.becomes == "unstable"))
    brackets = [Bracket("a", None, 1.0, "unstable", 5.0, 0.96, 1.08), Bracket("b", None, 2.1, "stable", 9.0, 1.9, 2.3)]
    halve(brackets, setup, TOL, "{:.6g} kg", directed=directed)
    for b, (lo, hi) in zip(brackets, [(0.96, 1.08), (1.9, 2.3)], strict=True):
        assert not b.note
        assert b.below is (b.becomes == "unstable")
        assert b.lo <= x0[b.law] <= b.hi and b.hi / b.lo - 1 <= TOL
        assert b.runs == 2 + halvings(lo, hi, TOL) == len(b.verdicts) == len(b.run_verdicts)
        assert sorted(b.verdicts)[0] == lo and sorted(b.verdicts)[-1] == hi
        assert math.sqrt(lo * hi) in b.verdicts  # the first halving at the geometric middle
        assert b.simulation == pytest.approx(math.sqrt(b.lo * b.hi), rel=1e-15)
        out = b.to_json(verdicts=True)
        assert out["relative_difference"] == pytest.approx(b.simulation / b.linear - 1, rel=1e-12)
        assert all(v is ((k < x0[b.law]) == (b.becomes == "unstable")) for k, v in out["verdicts"])
        assert "verdicts" not in b.to_json()
    # both ends in one batch, then one batch a round while any bracket is open
    rounds = max(halvings(0.96, 1.08, TOL), halvings(1.9, 2.3, TOL))
    assert batches[0] == 4 and len(batches) == 1 + rounds


def test_ends_that_disagree_against_the_linear_loop_close_a_directed_search(monkeypatch):
    # the linear loop says stable below, the runs say unstable below
    threshold_runs(monkeypatch, lambda b, x: x > 1.0)
    free, directed = (Bracket("a", None, 1.0, "unstable", 5.0, 0.95, 1.05) for _ in range(2))
    halve([directed], setup, TOL, "{:.6g} kg", directed=True)
    assert directed.note == "bracket ends in simulation False, True; the linear loop says True, False"
    assert directed.simulation is None and directed.runs == 2
    halve([free], setup, TOL, "{:.6g} kg")
    assert not free.note and free.below is False and free.lo <= 1.0 <= free.hi


def test_ends_not_told_apart_and_an_undetermined_run_close_with_a_note(monkeypatch):
    threshold_runs(monkeypatch, lambda b, x: True)
    same = Bracket("a", None, 1.0, "unstable", 5.0, 0.95, 1.05)
    halve([same], setup, TOL, "{:.6g} kg")
    assert same.note == "bracket ends not told apart in simulation (True, True)" and same.simulation is None
    threshold_runs(monkeypatch, lambda b, x: None if 0.95 < x < 1.05 else x < 1.0)
    lost = Bracket("a", None, 1.0, "unstable", 5.0, 0.95, 1.05)
    halve([lost], setup, TOL, "x = {:.6g} kg")
    assert lost.note == f"undetermined verdict at x = {math.sqrt(0.95 * 1.05):.6g} kg"
    assert lost.runs == 3 and lost.simulation is None and lost.run_verdicts[math.sqrt(0.95 * 1.05)] == "undetermined"

