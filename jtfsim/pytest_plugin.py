"""The pytest plugin (entry point `pytest11`): scenario files with an `expect` section as test items.

``pytest --jtfsim-scenarios DIR`` (or ``jtfsim_scenarios = DIR ...`` in the ini file) collects
every YAML file with an `expect` section below DIR as one item per scenario (named by its
file, ``::run``) and per joint of an arm (``::joint_1``, ``::joint_2``), with the checks and
messages of `jtfsim check`. Given on the command line without test paths, only those
directories are collected; with paths, or from the ini file, they are collected besides the
tests. Items work with -k, -x, --junitxml and pytest-xdist (each item runs its file in its own
process; a file's items share one run within a process, so ``--dist loadfile`` runs each once).
"""

from __future__ import annotations

from pathlib import Path

import pytest

OPTION = "--jtfsim-scenarios"
INI = "jtfsim_scenarios"
WHOLE_RUN = "run"  # the item of a scenario's own (not per-joint) expectations


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("jtfsim", "jtfsim scenario checks")
    group.addoption(
        OPTION,
        action="append",
        default=[],
        metavar="DIR",
        help="collect every scenario file with an expect: section below DIR (may be repeated)",
    )
    parser.addini(INI, "directories of scenario files with expect: sections to collect", type="paths", default=[])


def _directories(config: pytest.Config) -> list[Path]:
    given = [Path(d) for d in config.getoption(OPTION)]
    return [d.resolve() for d in given] if given else [Path(d).resolve() for d in config.getini(INI)]


def pytest_configure(config: pytest.Config) -> None:
    directories = _directories(config)
    for directory in directories:
        if not directory.is_dir():
            raise pytest.UsageError(f"{OPTION} {directory}: not a directory")
    if not directories:
        return
    named_paths = config.args_source == pytest.Config.ArgsSource.ARGS
    if config.getoption(OPTION) and not named_paths:
        config.args = [str(d) for d in directories]
    else:
        config.args = [*config.args, *(str(d) for d in directories if str(d) not in config.args)]


def pytest_collect_file(file_path: Path, parent: pytest.Collector):
    directories = _directories(parent.config)
    if file_path.suffix not in (".yaml", ".yml") or not any(file_path.resolve().is_relative_to(d) for d in directories):
        return None  # jtfsim is imported only where there are scenarios to check
    from jtfsim import scenario as sc
    from jtfsim.errors import JtfsimError

    try:
        has_expectations = "expect" in sc.read_yaml(file_path)
    except JtfsimError as err:
        return ScenarioFile.from_parent(parent, path=file_path, problem=str(err))
    return ScenarioFile.from_parent(parent, path=file_path) if has_expectations else None


class ScenarioFile(pytest.File):
    """A scenario file: one item per subject of its `expect` section; run once, when its first item runs."""

    def __init__(self, *args, problem: str = "", **kwargs):
        super().__init__(*args, **kwargs)
        self.problem = problem
        self._outcomes = None

    def collect(self):
        from jtfsim import limits
        from jtfsim.checks.targets import load_target
        from jtfsim.errors import JtfsimError

        if self.problem:
            raise self.CollectError(self.problem)
        try:
            self.target = load_target(self.nodeid, self.path, [], limits.Limits.of(False))
        except JtfsimError as err:
            raise self.CollectError(str(err)) from None
        for subject, _ in self.target.scenario.expect.subjects():
            yield ScenarioItem.from_parent(self, name=subject or WHOLE_RUN, subject=subject)

    def outcomes(self) -> dict:
        if self._outcomes is None:
            from jtfsim.checks.runner import check_here

            self._outcomes = {o.subject: o for o in check_here([self.target])[0]}
        return self._outcomes


class ExpectationFailed(Exception):
    """An expectation of a scenario does not hold (its one line is the message)."""


class ScenarioItem(pytest.Item):
    def __init__(self, *args, subject: str, **kwargs):
        super().__init__(*args, **kwargs)
        self.subject = subject

    def runtest(self) -> None:
        found = self.parent.outcomes()[self.subject]
        if not found.passed:
            raise ExpectationFailed(found.line())

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, ExpectationFailed):
            return str(excinfo.value)
        return super().repr_failure(excinfo, style)

    def reportinfo(self):
        return self.path, None, f"{self.path.name}::{self.name}"
