"""The Python interface: the pipeline through ``import vtsafety as vts``, and every file kind read
back as xarray objects that agree with a plain h5py read of the same file."""

from __future__ import annotations

import json
import subprocess
import sys

import h5py
import numpy as np
import pytest

import vtsafety as vts

xr = pytest.importorskip("xarray")

SCENARIO = """
name: api
irregularity: {wavelength_min: 2 m, wavelength_max: 30 m, frequencies: 128, spacing: 0.25 m}
sampling: {method: sobol, points: 4, seed: 11, probability_accuracy: 0.5}
operation: {speeds: [300 km/h]}
solver: {time_step: auto, lead_in: 10 m, evaluation_length: 20 m, output_spacing: 0.5 m}
track: {rail_modes: paper}
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    d = tmp_path_factory.mktemp("api")
    scenario = vts.scenario_from_text(SCENARIO)
    vts.sample(scenario, d / "samples.h5")
    summary = vts.simulate(d / "samples.h5", d / "histories.h5")
    assert summary.ok == 4
    vts.evolve(d / "histories.h5", d / "evolution.h5", grid=48)
    vts.report(d / "evolution.h5", d / "report", plots=False)
    return d


def test_import_is_light_and_names_the_api():
    code = "import sys, vtsafety as v; print('numba' in sys.modules, 'h5py' in sys.modules, callable(v.open_evolution))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "False", "True"]
    with pytest.raises(AttributeError):
        vts.no_such_function  # noqa: B018


def test_the_pipeline_runs_through_the_api(study):
    summary = json.loads((study / "report" / "summary.json").read_text())
    assert summary["overall"]["verdict"] in ("pass", "fail") and summary["speeds"][0]["speed_kmh"] == 300


def _every_variable_has_cf_attributes(ds):
    for name, var in ds.variables.items():
        assert "units" in var.attrs and "long_name" in var.attrs, name


def test_samples_as_xarray_match_h5py(study):
    ds = vts.open_samples(study / "samples.h5")
    with h5py.File(study / "samples.h5", "r") as f:
        np.testing.assert_array_equal(ds["theta"].values, f["theta"][()])
        np.testing.assert_array_equal(ds["probability"].values, f["probability"][()])
        assert ds["theta"].dims == ("point", "variable")
        assert list(ds["variable"].values) == [v.decode() for v in f["variable"][()]]
    assert all(isinstance(v, str) for v in ds["variable"].values)  # decoded text
    _every_variable_has_cf_attributes(ds)


def test_histories_as_xarray_match_h5py(study):
    ds = vts.open_histories(study / "histories.h5")
    assert ds["histories"].dims == ("speed_kmh", "point", "channel", "position")
    assert ds["speed_kmh"].values.tolist() == [300.0] and ds["speed_kmh"].attrs["units"] == "km/h"
    assert ds["speed_m_s"].values[0] == pytest.approx(300 / 3.6)
    with h5py.File(study / "histories.h5", "r") as f:
        names = [c.decode() for c in f["channel"][()]]
        k = names.index("derailment_left")
        np.testing.assert_array_equal(ds["histories"].sel(channel="derailment_left", point=2).values[0],
                                      f["histories"][0, 2, k])
        np.testing.assert_array_equal(ds["extreme_max"].values, f["extreme_max"][()])
        np.testing.assert_array_equal(ds["sperling_vertical"].values, f["sperling_vertical"][()])
    _every_variable_has_cf_attributes(ds)


def test_evolution_as_a_datatree_matches_h5py(study):
    tree = vts.open_evolution(study / "evolution.h5")
    with h5py.File(study / "evolution.h5", "r") as f:
        assert sorted(tree["indices"].children) == sorted(f["indices"].keys())
        rel = tree["indices/derailment_left"]["reliability"]
        assert rel.dims == ("speed_kmh", "position")
        np.testing.assert_array_equal(rel.values, f["indices/derailment_left/reliability"][()])
        np.testing.assert_array_equal(tree["first_passage_reliability"].values, f["first_passage_reliability"][()])
        assert tree["indices/derailment_left"].attrs["limit_kind"] == f["indices/derailment_left"].attrs["limit_kind"]
    # the index groups see the root's axes
    assert rel.sel(speed_kmh=300).position.size == tree["position"].size
    _every_variable_has_cf_attributes(tree["indices/derailment_left"].to_dataset())


def test_every_file_kind_is_plain_hdf5_with_units_and_descriptions(study):
    for name in ("samples.h5", "histories.h5", "evolution.h5"):
        with h5py.File(study / name, "r") as f:
            def check(path, obj):
                if isinstance(obj, h5py.Dataset):
                    assert "units" in obj.attrs and "description" in obj.attrs, (name, path)
                    assert obj.attrs.get("long_name") == obj.attrs["description"], (name, path)  # CF
                    obj[()]  # readable without vtsafety (Fletcher-32 is a standard HDF5 filter)

            f.visititems(check)


def test_a_damaged_file_is_refused_by_the_readers(study, tmp_path):
    from vtsafety.errors import StoreError

    bad = tmp_path / "evolution.h5"
    bad.write_bytes((study / "evolution.h5").read_bytes())
    with h5py.File(bad, "r+") as f:
        f.attrs["vts_format"] = 99
    with pytest.raises(StoreError, match="layout version 99"):
        vts.open_evolution(bad)
    with pytest.raises(StoreError, match="is a evolution file|is an? evolution file|expected a histories"):
        vts.open_histories(study / "evolution.h5")


@pytest.mark.timeout(600)
def test_the_example_script_runs(tmp_path):
    # examples/small_study.py (a jupytext percent script) runs the pipeline through the API and
    # draws the paper's figures with xarray: it must keep working
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "examples" / "small_study.py"
    proc = subprocess.run([sys.executable, str(script), str(tmp_path / "study")], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for name in ("fig13_load_reduction_350kmh.png", "fig14_extremes.png", "sample_derailment_left.png",
                 "report/index.html"):
        assert (tmp_path / "study" / name).is_file(), name
    assert "16 samples ok, 0 failed" in proc.stdout  # 8 points at 2 speeds


def test_steps_stay_callable_after_their_modules_are_imported():
    import vtsafety.report  # noqa: F401 - binds vtsafety.report to the package
    import vtsafety.simulate  # noqa: F401

    assert callable(vts.simulate) and callable(vts.report) and callable(vts.sample)
    with pytest.raises(Exception, match="no such file"):
        vts.simulate("/nonexistent/samples.h5", "/tmp/never.h5")
