"""Dask as the `dask` extra: a one-line error naming it when missing, and the caller's own cluster
(`run_sweep(..., client=...)`: a LocalCluster here, dask-jobqueue's SLURMCluster on a cluster)."""

import shutil
import sys
import tomllib

import pytest
import yaml
from cli_helpers import assert_one_error_line, run_cli
from conftest import ROOT, SCENARIOS

from jtfsim.api.sweeps import run_sweep as api_run_sweep
from jtfsim.errors import JtfsimError
from jtfsim.sweep import run_sweep

BASE = "dynamic_load_0.7_unity.yaml"
TINY = {
    "set": {"duration_s": 0.2},
    "grid": {"plant.link.load_inertia": [0.5, 1.5]},
    "boundaries": {"enabled": False},
}


@pytest.fixture
def sweep_file(tmp_path):
    shutil.copy(SCENARIOS / BASE, tmp_path / BASE)
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({"base": BASE, **TINY}, sort_keys=False))
    return path


@pytest.fixture
def without_dask(monkeypatch):
    """An environment where `import dask.distributed` fails, as after a plain `pip install -e .`."""
    for name in [m for m in sys.modules if m == "dask" or m.startswith(("dask.", "distributed"))]:
        monkeypatch.delitem(sys.modules, name)
    for name in ("dask", "dask.distributed", "distributed"):
        monkeypatch.setitem(sys.modules, name, None)  # None in sys.modules: the import raises ImportError


def test_dask_is_an_extra_not_a_dependency_and_the_tests_install_it():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert not [d for d in project["dependencies"] if d.startswith(("dask", "distributed"))]
    assert any(d.startswith("dask[distributed]") for d in project["optional-dependencies"]["dask"])
    assert any(d.startswith("dask[distributed]") for d in project["optional-dependencies"]["test"])


def test_a_scheduler_without_dask_is_one_line_naming_the_extra(sweep_file, tmp_path, without_dask):
    out = tmp_path / "out"
    code, _, err = run_cli("sweep", sweep_file, "--scheduler", "local", "--out", out, "--no-plots")
    assert_one_error_line(code, err, "--scheduler", "dask[distributed]", "pip install -e '.[dask]'")
    assert not out.exists()  # nothing half-written


def test_a_sweep_without_a_scheduler_runs_without_dask(sweep_file, tmp_path, without_dask):
    got = run_sweep(sweep_file, tmp_path / "out", progress=False)
    assert got.computed == 2 and sys.modules["dask"] is None  # nothing imported Dask


def test_run_sweep_on_the_callers_cluster_object_matches_the_batch_engine(sweep_file, tmp_path):
    from dask.distributed import Client, LocalCluster

    expected = run_sweep(sweep_file, tmp_path / "batch", progress=False)  # another engine, same cases
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        got = api_run_sweep(sweep_file, tmp_path / "cluster", client=cluster)
        with Client(cluster) as client:
            again = api_run_sweep(sweep_file, tmp_path / "client", client=client)
            assert client.status == "running"  # the caller's client is left as it was given
        assert cluster.status.name == "running"
    assert got.table_path.read_bytes() == expected.table_path.read_bytes()
    assert again.table_path.read_bytes() == expected.table_path.read_bytes()
    assert got.computed == again.computed == 2


def test_a_cluster_without_workers_fails_in_one_line_naming_the_remedy(sweep_file, tmp_path):
    from dask.distributed import LocalCluster

    # a SLURMCluster before its jobs start: a scheduler without workers
    with LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster:
        with pytest.raises(JtfsimError, match=r"^client: no Dask worker joined within 0.2 s \(scale the cluster"):
            run_sweep(sweep_file, tmp_path / "out", progress=False, client=cluster, scheduler_timeout_s=0.2)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"client": object()}, r"client: expected a dask.distributed Client or a cluster object .* got object"),
        ({"client": object(), "scheduler": "local"}, r"client and scheduler: give one"),
        ({"client": object(), "executor": "batch"}, r"client: runs on Dask; executor 'batch' would ignore it"),
    ],
)
def test_bad_clients_are_refused_before_anything_is_written(sweep_file, tmp_path, kwargs, match):
    with pytest.raises(JtfsimError, match=match):
        run_sweep(sweep_file, tmp_path / "out", progress=False, **kwargs)
    assert not (tmp_path / "out").exists()
