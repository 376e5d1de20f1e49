"""The robustness study: seeded draws over the stated ranges, and the report section it writes."""

import csv
import json

import pytest
from cli_helpers import run_cli

from jtfsim.experiments import robustness
from jtfsim.scenario import from_dict


def test_draws_are_seeded_within_their_ranges_and_on_the_time_grid():
    a, b = robustness.draw(16), robustness.draw(16)
    assert a == b  # the same seed, the same sets
    assert robustness.draw(16, seed=1) != a
    defaults = from_dict({})
    step = defaults.simulation.timestep_s
    for values in a:
        for key, (lo, hi) in robustness.RANGES.items():
            default = robustness._default(key)
            # the delay is rounded to the physics step: half a step of slack on the factor
            slack = 0.5 * step / default if key == "actuator.delay_s" else 1e-12
            assert lo - slack <= values[key] / default <= hi + slack, key
        assert abs(values["actuator.delay_s"] / step - round(values["actuator.delay_s"] / step)) < 1e-9
        from_dict({}).with_values(values)  # every drawn set is a valid scenario


def test_the_cli_refuses_a_silly_count(tmp_path):
    for bad in ("0", "-3", "2.5", "1e9"):
        code, _, err = run_cli("reproduce", "--robustness", bad, "--out", tmp_path / "r")
        assert code == 2 and "--robustness" in err and err.count("\n") == 1
    assert not (tmp_path / "r").exists()


@pytest.mark.slow
def test_robustness_section_and_csv(tmp_path):
    out = tmp_path / "rep"
    code, _, err = run_cli("reproduce", "--quick", "--robustness", "2", "--out", out)
    assert code == 0, err
    summary = json.loads((out / "summary.json").read_text())
    rob = summary["robustness"]
    assert rob["sets"] == 2 and set(rob["fraction_holding"]) == {c["id"] for c in summary["claims"]}
    rows = list(csv.DictReader(open(out / "robustness.csv")))
    assert len(rows) == 2
    for claim, fraction in rob["fraction_holding"].items():
        assert fraction == sum(int(r[f"holds_{claim}"]) for r in rows) / 2
    assert "## Robustness of the claims to the assumed parameters" in (out / "report.md").read_text()


def test_robustness_csv_has_a_fixed_precision_that_reads_back_to_the_sets_run(tmp_path):
    from jtfsim.experiments.section import Section

    sets = robustness.draw(64)
    outcomes = [{"a": i % 2 == 0} for i in range(len(sets))]
    robustness.RobustnessExperiment(len(sets)).write_files(
        Section("robustness", {}, {}, [], {"sets": sets, "outcomes": outcomes}), tmp_path
    )
    rows = list(csv.DictReader(open(tmp_path / "robustness.csv")))
    assert len(rows) == 64
    for row, values in zip(rows, sets, strict=True):
        for key in robustness.RANGES:
            cell = row[key]
            assert float(cell) == values[key], (key, cell)  # reads back to the value that was run
            mantissa = cell.split("e")[0].replace("-", "").replace(".", "").lstrip("0")
            assert len(mantissa) <= 6, cell  # no float-repr noise (0.0006000000000000001)
    delays = {row["actuator.delay_s"] for row in rows}
    assert delays <= {f"{k / 10000:g}" for k in range(1, 20)}  # whole physics steps, written as such
