"""Every script in examples/ runs headless with short durations and writes only its figure, where --out says."""

import os
import subprocess
import sys

import pytest
from conftest import ROOT

EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
# what each example must print: its conclusion, which the quick runs already reach
EXPECTED = {
    "01_compare_feedback": ["1.9  unity  unstable", "1.9   hinf    stable"],
    "02_design_inspect": ["PID loop: gain margin", "unity at 1.9 kg m²: max |z|"],
    "03_inertia_sweep": ["unity: becomes unstable at", "none: becomes unstable at"],
    "04_fig6_sensitivity": ["hinf:", "dB below no JTF in 5-30 Hz"],
    "05_custom_law": ["PID + H-inf (built in)", "PD + gravity feed-forward", "has no linear realisation"],
}


def test_every_example_is_listed():
    assert [p.stem for p in EXAMPLES] == sorted(EXPECTED)


# the first script in the default run, the others (4-5 s each) with -m slow: the run's five minutes
@pytest.mark.parametrize(
    "path",
    [pytest.param(p, id=p.stem, marks=() if i == 0 else pytest.mark.slow) for i, p in enumerate(EXAMPLES)],
)
def test_example_runs(path, tmp_path):
    # with --out its figure is saved there as a PNG, and nothing else is written anywhere
    env = {**os.environ, "MPLBACKEND": "Agg", "JTFSIM_EXAMPLES_QUICK": "1"}
    cwd, figures = tmp_path / "cwd", tmp_path / "figures"
    cwd.mkdir()
    proc = subprocess.run(
        [sys.executable, str(path), "--out", str(figures)], cwd=cwd, env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    for text in EXPECTED[path.stem]:
        assert text in proc.stdout, proc.stdout
    assert list(cwd.iterdir()) == []
    (saved,) = figures.iterdir()
    assert saved.name == f"{path.stem}.png" and saved.read_bytes().startswith(b"\x89PNG")
