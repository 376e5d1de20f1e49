"""Designs by the hash of their inputs: in memory for this process, on disk shared by processes.

The disk layer lives in the user's cache directory (platformdirs), or `JTFSIM_CACHE_DIR`
(off with `JTFSIM_NO_CACHE`);
entries are JSON written to a temporary file and renamed into place, so several processes
(sweep workers, Dask) may write the same key at once and a reader sees a whole entry or
none. An entry that does not parse is ignored and rebuilt. Importing this module costs no
python-control: a cache hit needs no synthesis code at all.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
from pathlib import Path

import platformdirs

from jtfsim.errors import JtfsimError, JtfsimWarning
from jtfsim.files.formats import write_text_atomic
from jtfsim.files.opening import read_regular
from jtfsim.hinf.check import names_load_range
from jtfsim.hinf.result import TorqueFilterDesign
from jtfsim.plant.effects import plant_effects
from jtfsim.scenario import Hinf, HinfSpec, Scenario
from jtfsim.version import __version__

ALGORITHM_VERSION = "2"  # part of every key: bump when the design procedure changes
CACHE_DIR_VARIABLE = "JTFSIM_CACHE_DIR"
NO_CACHE_VARIABLE = "JTFSIM_NO_CACHE"  # set (to anything but "" or "0"): no disk cache
MAX_ENTRY_BYTES = 1024 * 1024  # an entry of a design of order 40 is a few kB


def hinf_spec(scenario: Scenario) -> HinfSpec:
    """The scenario's H-infinity spec, or JtfsimError if its torque feedback is not {hinf: ...}."""
    feedback = scenario.controller.torque_feedback
    if not isinstance(feedback, Hinf):
        raise JtfsimError(f"controller.torque_feedback: expected {{hinf: {{...}}}}, found {feedback!r}")
    return feedback.hinf


def design_key(scenario: Scenario) -> str:
    """Hash of everything the design depends on (spec, plant, actuator, PID, rate) and the version."""
    spec = hinf_spec(scenario)
    data = {
        "jtfsim": __version__,
        "algorithm": ALGORITHM_VERSION,
        "spec": spec.model_dump(mode="json"),
        "plant": scenario.plant.model_dump(mode="json"),
        "actuator": scenario.actuator.model_dump(mode="json"),
        "rate_hz": scenario.controller.rate_hz,
        "pid": scenario.controller.pid.model_dump(mode="json"),
    }
    # no weight depends on the link: W1 = load builds Lambda at the listed load_inertias without
    # gravity (weights.load_weight_rows), so cases that differ only in their load share a design
    data["plant"].pop("link")
    if not names_load_range(spec):  # but a design checked at the scenario's own load (hinf/check.py) depends on it
        data["checked_at_load"] = scenario.plant.link.inertia
    if spec.nominal_plant is None:  # the scenario's own plant: the key every earlier design was stored under
        data["spec"].pop("nominal_plant")
    if scenario.plant.gear_ratio == 1.0:  # direct drive: the key every earlier design was stored under
        data["plant"].pop("gear_ratio")
    # the design's actuator model is the nominal one: the unmodelled current loop is what it lacks
    data["actuator"].pop("unmodelled")
    # only the effects' linear parts enter a design: the nonlinear ones (cogging, ripple,
    # friction) share the design of the joint without them
    built = plant_effects(scenario)
    data["plant"]["effects"] = [e for e, b in zip(data["plant"]["effects"], built, strict=True) if not b.nonlinear]
    if not data["plant"]["effects"]:  # no effects: the key every earlier design was stored under
        data["plant"].pop("effects")
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:24]


def user_cache_directory() -> Path:
    """`JTFSIM_CACHE_DIR` if set, else the platform's user cache directory for jtfsim."""
    override = os.environ.get(CACHE_DIR_VARIABLE)
    if override:
        return Path(override)
    return Path(platformdirs.user_cache_dir("jtfsim")) / "designs"


class DesignCache:
    """Designs in memory, and (with a directory) as one JSON file per key on disk."""

    def __init__(self, directory: str | Path | None):
        self.directory = None if directory is None else Path(directory)
        self._memory: dict[str, TorqueFilterDesign] = {}
        self.computed = 0  # designs put by this process (cache misses)

    def _path(self, key: str) -> Path:
        return self.directory / f"hinf-{key}.json"

    def get(self, key: str, scenario: Scenario | None = None) -> TorqueFilterDesign | None:
        """The design stored under `key`, or None (a damaged disk entry counts as none).

        With `scenario` (whose `design_key` is `key`), a disk entry must also be the design of
        that scenario (`check_entry`); one that is not is ignored, with one warning, and rebuilt.
        """
        if key in self._memory:
            return self._memory[key]
        if self.directory is None:
            return None
        try:
            raw = read_regular(self._path(key), MAX_ENTRY_BYTES)  # no link, FIFO or device
            data = json.loads(raw.decode("utf-8"))
            design = TorqueFilterDesign.from_json(data)
        except (OSError, ValueError, KeyError, TypeError, AttributeError, RecursionError):
            return None
        problem = check_entry(data, design, key, scenario)
        if problem:
            warnings.warn(
                f"design cache entry {self._path(key).name}: {problem}; designing again",
                JtfsimWarning,
                stacklevel=3,
            )
            return None
        self._memory[key] = design
        return design

    def put(self, key: str, design: TorqueFilterDesign) -> None:
        """Store a design this process computed (counted in `computed`)."""
        self.add(key, design)
        self.computed += 1

    def add(self, key: str, design: TorqueFilterDesign) -> None:
        """Store a design; a disk that cannot be written leaves it in memory only."""
        self._memory[key] = design
        if self.directory is None:
            return
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            write_text_atomic(self._path(key), json.dumps({**design.to_json(), "key": key}))
        except OSError:
            pass  # a cache is an optimisation: a read-only or full disk only costs a redesign

    def remember(self, key: str, design: TorqueFilterDesign) -> None:
        """Hold a design another process computed (and stored) in memory, without counting it."""
        self._memory[key] = design

    def clear(self) -> None:
        """Forget what this process holds in memory (disk entries stay)."""
        self._memory.clear()


MAX_ORDER = 1000  # of a stored Q: the schema's bound on hinf.order


def check_entry(data: dict, design: TorqueFilterDesign, key: str, scenario: Scenario | None) -> str:
    """What is wrong with a disk entry read under `key` ("" if nothing): the key it was written
    under, the spec and control period of `scenario`, the filter's shape, finiteness and stability,
    and the record of its sampled loop at the design loads (hinf/check.py), present and stable."""
    if data.get("key") != key:
        return "written under another key (or by an older jtfsim)"
    if scenario is not None:
        if design.spec != hinf_spec(scenario).model_dump(mode="json"):
            return "its spec is not the scenario's"
        if design.q_discrete.dt != scenario.control_period_s:
            return "its control period is not the scenario's"
    qd = design.q_discrete
    numbers = [*design.q_num, *design.q_den, *qd.num, *qd.den, *(x for row in qd.sections or () for x in row)]
    if not all(math.isfinite(x) for x in numbers):
        return "it holds non-finite numbers"
    if not (1 <= len(qd.den) <= MAX_ORDER + 1 and len(qd.num) <= len(qd.den) and qd.den[0] == 1.0):
        return "its filter has the wrong shape"
    sections = qd.sections
    if sections is not None and not (
        1 <= len(sections) <= max(1, math.ceil((len(qd.den) - 1) / 2))
        and all(len(row) == 6 for row in sections)
    ):
        return "its second-order sections do not match its order"
    if not _stable(qd.den) or sections is not None and not all(_stable(row[3:]) for row in sections):
        return "its filter is not stable"
    if not design.load_checks:  # None or empty: every design is checked at a load now
        return "it was not checked on the sampled loop at its design loads (an older jtfsim)"
    if not all(c.stable for c in design.load_checks):
        return "its sampled loop is unstable at a design load"
    return ""


def _stable(den) -> bool:
    """All roots of the discrete denominator strictly inside the unit circle."""
    import numpy as np

    return bool(np.all(np.abs(np.roots(np.asarray(den, float))) < 1.0)) if len(den) > 1 else True


_default: DesignCache | None = None


def disk_cache_disabled() -> bool:
    """Whether `JTFSIM_NO_CACHE` turns the disk cache off (``jtfsim --no-cache`` sets it)."""
    return os.environ.get(NO_CACHE_VARIABLE, "") not in ("", "0")


def default_cache() -> DesignCache:
    """The process's shared cache, on disk in `user_cache_directory()` unless `set_default_cache` changed it."""
    global _default
    if _default is None:
        _default = DesignCache(None if disk_cache_disabled() else user_cache_directory())
    return _default


def set_default_cache(cache: DesignCache | None) -> None:
    """Replace the process's default cache (None: rebuild it from the environment on next use)."""
    global _default
    _default = cache
