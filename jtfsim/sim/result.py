"""What a run produces: its typed metrics, its time series and the scenario that made them."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from jtfsim.errors import JtfsimError, expect
from jtfsim.estimation.growth import DominantMode
from jtfsim.files import formats, outputs
from jtfsim.scenario import Scenario
from jtfsim.sim import tables
from jtfsim.sim.channels import joint_series

VERDICTS = ("stable", "unstable", "undetermined", "non_finite")
VERDICT_OF = {True: "stable", False: "unstable", None: "undetermined"}  # by `stable`, numbers finite


@dataclass(frozen=True)
class SlowestMode:
    """The loop's slowest mode identified from a run's log (`jtfsim.sim.modes`), with the 95 %
    interval of its growth rate: the estimate a run's verdict rests on."""

    frequency_hz: float
    growth_rate_per_s: float  # > 0 grows, < 0 decays
    low_per_s: float  # the interval's ends [1/s]
    high_per_s: float
    # "stochastic" (AR on the noise-driven response), "stochastic integral" (AR on the law's
    # integral of the error, where a PID integrator's mode shows), "transient" (subspace fit of the free
    # response) or "transient envelope" (the slope of its log RMS)
    method: str


@dataclass(frozen=True)
class RunMetrics:
    """Verdict and error metrics of one run (units in the names; None: not measurable).

    Attributes
    ----------
    stable : bool or None
        The verdict as a flag; None when neither the run nor its log settles it (see
        ``stability_note``).
    diverged : bool
        The run was ended early by a divergence rule.
    verdict : str
        ``"stable"``, ``"unstable"``, ``"undetermined"`` or ``"non_finite"`` (a numerical failure).
    divergence : str
        Why the run ended early; ``""`` if it ran its full duration.
    rms_error_rad, max_abs_error_rad : float
        Tracking error theta - reference over the logged ticks [rad].
    growth_rate_per_s : float or None
        Envelope growth rate on the longest unsaturated stretch [1/s]; > 0 grows.
    dominant_mode : DominantMode or None
        Subspace (ESPRIT) estimate of the dominant pole on the same stretch.
    stability_note : str
        Why the verdict is undetermined, or how it was reached where the slowest mode could
        not be identified.
    final_time_s : float
        Simulated time at the end of the run [s].
    saturated_fraction : float
        Share of ticks with the motor command at its torque limit.
    rms_motor_torque : float
        RMS of the motor command u [N m].
    slowest_mode : SlowestMode or None
        The loop's slowest mode identified from the log with its growth's 95 % interval (the
        verdict's estimate); None where it could not be identified (``stability_note`` says why).
    """

    stable: bool | None  # None: neither the run nor its log settles it (see stability_note)
    diverged: bool
    verdict: str  # "stable", "unstable", "undetermined" or "non_finite" (a numerical failure)
    divergence: str  # why the run ended early, "" if it ran its full duration
    rms_error_rad: float
    max_abs_error_rad: float
    growth_rate_per_s: float | None  # envelope growth on the longest unsaturated stretch
    dominant_mode: DominantMode | None  # subspace estimate on the same stretch
    stability_note: str  # why undetermined, or how decided without the slowest mode
    final_time_s: float
    saturated_fraction: float
    rms_motor_torque: float
    slowest_mode: SlowestMode | None = None

    def to_json(self) -> dict[str, Any]:
        """Plain data (the layout of metrics.json and of sweep records)."""
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> RunMetrics:
        """The metrics `to_json` wrote.

        Parameters
        ----------
        data : dict
            A mapping as `to_json` (or metrics.json) has it.

        Returns
        -------
        RunMetrics

        Raises
        ------
        TypeError
            `data` is not such a mapping: a key missing or unknown, or a value of the wrong type
            (a number where text belongs, text where a number does, a verdict not in VERDICTS).
        """
        if not isinstance(data, dict):
            raise TypeError(f"metrics must be a mapping, not {type(data).__name__}")
        data = {"slowest_mode": None, **data}  # metrics written before it was identified
        if set(data) != set(_METRIC_TYPES):
            raise TypeError("metrics must have exactly the fields of RunMetrics")
        for name, kind in _METRIC_TYPES.items():
            if not _is(data[name], kind):
                raise TypeError(f"metrics {name}: expected {kind}, found {type(data[name]).__name__}")
        if data["verdict"] not in VERDICTS:
            raise TypeError(f"metrics verdict: expected one of {', '.join(VERDICTS)}")
        mode = data["dominant_mode"]
        known = {f.name for f in fields(DominantMode)}
        if mode is not None and (
            not {"frequency_hz", "growth_rate_per_s"} <= set(mode) <= known
            or not all(_is(v, "number") for v in mode.values())
        ):
            raise TypeError("metrics dominant_mode: expected frequency_hz and growth_rate_per_s")
        slowest = data["slowest_mode"]
        numbers = {f.name for f in fields(SlowestMode)} - {"method"}
        if slowest is not None and (
            set(slowest) != numbers | {"method"}
            or not isinstance(slowest["method"], str)
            or not all(_is(slowest[k], "number") for k in numbers)
        ):
            raise TypeError("metrics slowest_mode: expected " + ", ".join(f.name for f in fields(SlowestMode)))
        return cls(
            **{
                **data,
                "dominant_mode": None if mode is None else DominantMode(**mode),
                "slowest_mode": None if slowest is None else SlowestMode(**slowest),
            }
        )


# what each metric holds as JSON: a non-finite number is written as null, so numbers may be null
_METRIC_TYPES = {
    "stable": "flag or null",
    "diverged": "flag",
    "verdict": "text",
    "divergence": "text",
    "rms_error_rad": "number",
    "max_abs_error_rad": "number",
    "growth_rate_per_s": "number",
    "dominant_mode": "mapping or null",
    "stability_note": "text",
    "final_time_s": "number",
    "saturated_fraction": "number",
    "rms_motor_torque": "number",
    "slowest_mode": "mapping or null",
}


def _is(value: Any, kind: str) -> bool:
    if kind == "flag":
        return isinstance(value, bool)
    if kind == "flag or null":
        return value is None or isinstance(value, bool)
    if kind == "text":
        return isinstance(value, str)
    if kind == "mapping or null":
        return value is None or isinstance(value, dict)
    if value is None:
        return True
    if not isinstance(value, int | float) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(float(value))  # an integer of 400 digits is no metric
    except OverflowError:
        return False


@dataclass(eq=False)
class RunResult:
    """One run: the resolved scenario, the compiled model, the time series and the metrics.

    Attributes
    ----------
    scenario : Scenario
        The scenario as it was run, every default resolved.
    model_xml : str
        The compiled MJCF model.
    timeseries : dict of str to numpy.ndarray
        One array of shape (ticks,) per channel, in order: ``t`` [s], ``reference``,
        ``theta``, ``theta_link`` [rad], ``tau_s``, ``tau_s_measured``, ``u``, ``tau_d``,
        ``disturbance`` [N m]; ``result["theta"]`` is ``result.timeseries["theta"]``.
    metrics : RunMetrics
        The verdict and error metrics (an arm's: the worse joint's).
    joint_metrics : tuple of RunMetrics
        An arm's metrics per joint (joint 1 first); empty for one joint.

    Examples
    --------
    >>> import jtfsim
    >>> r = jtfsim.simulate({"duration_s": 0.2})
    >>> r["theta"].shape, r.metrics.verdict
    ((200,), 'stable')
    """

    scenario: Scenario
    model_xml: str
    timeseries: dict[str, np.ndarray]  # CHANNELS (jtfsim.sim.monitor) -> one value per logged tick
    metrics: RunMetrics
    # an arm's per-joint metrics (its `metrics` are the worse joint's); empty for one joint
    joint_metrics: tuple[RunMetrics, ...] = ()

    def __getitem__(self, channel: str) -> np.ndarray:
        """One logged channel by name (KeyError naming the channels there are)."""
        try:
            return self.timeseries[channel]
        except KeyError:
            raise KeyError(f"{channel!r}: the channels are {', '.join(self.timeseries)}") from None

    def to_dataframe(self):
        """The time series as a pandas DataFrame.

        Returns
        -------
        pandas.DataFrame
            One column per channel of ``timeseries``, one row per logged tick.

        Raises
        ------
        JtfsimError
            pandas is not installed (``pip install pandas``).
        """
        return formats.pandas("to_dataframe").DataFrame(
            {name: np.asarray(v) for name, v in self.timeseries.items()}
        )

    def to_pandas(self):
        """The time series as a pandas DataFrame indexed by time, with units.

        Returns
        -------
        pandas.DataFrame
            Index ``t`` [s]; one column per logged channel (an arm's per joint: ``theta_1``,
            ``theta_2``, ...); ``attrs["units"]`` gives each column's unit (``"rad"``,
            ``"N m"``), ``attrs["scenario"]`` and ``attrs["verdict"]`` the run's.

        Raises
        ------
        JtfsimError
            pandas is not installed (the ``data`` extra).
        """
        return tables.frame(self)

    def to_xarray(self):
        """The time series as an xarray Dataset on the time coordinate, with units.

        Returns
        -------
        xarray.Dataset
            Coordinate ``t`` [s]; one variable per channel with ``units`` and ``long_name``
            attributes; an arm's channels have a second dimension ``joint`` (1, 2).

        Raises
        ------
        JtfsimError
            xarray is not installed: ``pip install -e '.[data]'`` (the ``data`` extra).
        """
        return tables.dataset(self)

    def plot(self):
        """The run's figures in one: tracking error, motor torques, sensor torque (per joint).

        Returns
        -------
        matplotlib.figure.Figure
            Three rows (the figures ``jtfsim run`` saves), one column per joint; built without
            pyplot, so it changes no backend. A notebook shows it; ``fig.savefig(path)`` writes it.
        """
        from jtfsim.plots import runs

        series = [(title, ts, verdict) for _, title, ts, verdict in joint_series(self)]
        return runs.overview(series, self.scenario.joint_torque_limit)

    def _repr_html_(self) -> str:
        """A notebook's view: the verdict and error metrics in a table, then `plot`'s figure."""
        from jtfsim.plots import inline

        m = self.metrics
        rows = [
            ("verdict", m.verdict + (f" ({m.divergence})" if m.divergence else "")),
            ("rms tracking error [rad]", m.rms_error_rad),
            ("max tracking error [rad]", m.max_abs_error_rad),
            ("growth rate [1/s]", m.growth_rate_per_s),
            ("simulated [s]", m.final_time_s),
            ("rms motor torque [N m]", m.rms_motor_torque),
        ]
        figure = self.plot() if self.timeseries else None
        return inline.card(f"RunResult: {self.scenario.name}", rows, figure)

    def write(
        self, directory: str | Path, table_formats: Iterable[str] = formats.DEFAULT_TABLE_FORMATS
    ) -> None:
        """The run's files in an existing directory, as they are (no output rules; see `save`).

        Parameters
        ----------
        directory : str or pathlib.Path
            An existing directory to write scenario.yaml, model.xml, timeseries.* and
            metrics.json into.
        table_formats : iterable of str, optional
            Time series formats among ``"npz"``, ``"csv"``, ``"mat"``, ``"parquet"``.
        """
        directory = Path(directory)
        table_formats = formats.table_formats(table_formats)
        formats.write_yaml(directory / "scenario.yaml", self.scenario.to_dict())
        (directory / "model.xml").write_text(self.model_xml)
        formats.write_table(directory, "timeseries", self.timeseries, table_formats)
        formats.write_json(directory / "metrics.json", self.metrics.to_json())
        if self.joint_metrics:
            formats.write_json(
                directory / "joint_metrics.json",
                {f"joint_{i}": m.to_json() for i, m in enumerate(self.joint_metrics, start=1)},
            )

    def save(
        self,
        directory: str | Path,
        table_formats: Iterable[str] = formats.DEFAULT_TABLE_FORMATS,
        *,
        overwrite: bool = False,
    ) -> Path:
        """Write what ``jtfsim run`` writes, but the figures, all files or none.

        Parameters
        ----------
        directory : str or pathlib.Path
            A new or empty directory (the command line's rules, `jtfsim.files.outputs`).
        table_formats : iterable of str, optional
            Time series formats among ``"npz"``, ``"csv"``, ``"mat"``, ``"parquet"``
            (default npz and csv).
        overwrite : bool, optional
            Replace a run directory jtfsim wrote before (as ``--overwrite``); anything else is
            never replaced.

        Returns
        -------
        pathlib.Path
            The directory, holding scenario.yaml, model.xml, timeseries.* and metrics.json.

        Raises
        ------
        JtfsimError
            A directory holding anything jtfsim did not write, or an unknown format.
        """
        expect(directory, str | Path, "directory", "a directory path")
        expect(overwrite, bool, "overwrite", "True or False")
        if not isinstance(table_formats, str):
            expect(table_formats, Iterable, "table_formats", "format names such as ('npz', 'csv')")
            for name in table_formats:
                expect(name, str, "table_formats", "format names such as ('npz', 'csv')")
        table_formats = formats.table_formats(table_formats)
        try:
            target = outputs.check(directory, kind="run", overwrite=overwrite)
        except JtfsimError as err:  # the rules' messages name the command line's options
            text = str(err).replace("--out ", "directory ", 1).replace("--overwrite", "overwrite=True")
            raise JtfsimError(text.replace("another --out", "another directory")) from None
        with outputs.writing(target, "RunResult.save") as stage:
            self.write(stage, table_formats)
        return Path(directory)


@dataclass(frozen=True)
class CaseFailure:
    """A scenario of a batch that MuJoCo raised for: recorded, the other scenarios go on."""

    scenario: Scenario
    error: str
