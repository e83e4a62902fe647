"""evolve_file: histories.h5 -> evolution.h5 layout, failed samples, Monte Carlo mode, safety."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from _histories_factory import PAPER_CHANNELS, Channel, write_histories
from vtsafety.errors import ConfigError, StoreError
from vtsafety.pdem import evolve_file, load_index

N_POINT, N_POS = 60, 120
POS = 100.0 + 0.5 * np.arange(N_POS)


def _histories(seed=0, n_point=N_POINT, n_speed=1):
    """Seven channels: random-amplitude, random-phase cosines scaled to each index."""
    rng = np.random.default_rng(seed)
    scale = [0.2, 0.2, 0.1, 0.1, 8e3, 0.3, 0.6]
    h = np.empty((n_speed, n_point, 7, N_POS))
    for s in range(n_speed):
        for c in range(7):
            a = rng.uniform(0.5, 1.5, (n_point, 1))
            ph = rng.uniform(0, 2 * np.pi, (n_point, 1))
            h[s, :, c] = scale[c] * (1 + 0.3 * s) * a * np.cos(2 * np.pi * POS / 15.0 + ph)
    return h


def _write(path, h, p=None, **kw):
    n_point = h.shape[1]
    p = np.full(n_point, 1.0 / n_point) if p is None else p
    speeds = kw.pop("speeds", [83.33 + 10 * s for s in range(h.shape[0])])
    return write_histories(path, histories=h, probability=p, channels=PAPER_CHANNELS, positions=POS, speeds=speeds, **kw)


def test_layout_units_dims_and_provenance(tmp_path):
    src = _write(tmp_path / "h.h5", _histories(n_speed=2))
    out = tmp_path / "e.h5"
    summary = evolve_file(src, out, grid=64, pdf_every=10, jobs=2)
    assert summary.method == "pdem" and summary.indices == [c.name for c in PAPER_CHANNELS]
    with h5py.File(out, "r") as f, h5py.File(src, "r") as g:
        assert f.attrs["vts_kind"] == "evolution" and bool(f.attrs["complete"])
        assert f.attrs["scenario_sha256"] == g.attrs["scenario_sha256"]
        assert f.attrs["source_seed"] == g.attrs["seed"] and f.attrs["seed"] == g.attrs["seed"]
        assert f["scenario_yaml"].asstr()[()] == g["scenario_yaml"].asstr()[()]
        assert list(f["index"].asstr()[()]) == summary.indices
        np.testing.assert_array_equal(f["pdf_position"][()], POS[np.r_[np.arange(0, N_POS, 10), N_POS - 1]])

        def check(name, obj):
            if isinstance(obj, h5py.Dataset):
                assert "units" in obj.attrs and "description" in obj.attrs, name
                if not obj.is_scale and obj.ndim:
                    assert all(obj.dims[i].label for i in range(obj.ndim)), name

        f.visititems(check)
        g_h = f["indices/wheelset_lateral_force"]
        assert g_h["x"].attrs["units"] == "N" and g_h["pdf"].attrs["units"] == "1/(N)"
        assert [d.label for d in g_h["pdf"].dims] == ["speed", "pdf_position", "grid"]
        assert g_h["pdf"].shape == (2, 13, 64)
        assert f["indices/carbody_acc_lateral/extreme_x"].attrs["units"] == "1"  # two-sided: normalised
    d = load_index(out, "derailment_left")
    assert d["reliability"].shape == (2, N_POS) and np.all(np.isfinite(d["reliability"]))
    assert np.all(np.abs(d["mass"] - 1) < 1e-3)


def test_failed_samples_count_as_exceedance_not_renormalised_away(tmp_path):
    """Failed and never-run samples are a point mass beyond every limit: the result equals the
    run without them, renormalised, times (1 - failed probability), in closed form."""
    h = _histories(seed=3)
    rng = np.random.default_rng(9)
    p = rng.uniform(0.5, 1.5, N_POINT)
    p /= p.sum()
    status = np.ones((1, N_POINT), dtype=np.int8)
    failed = np.array([3, 17, 18, 40])
    status[0, failed] = 2
    status[0, 50] = 0  # never run: counts the same way
    excluded = np.r_[failed, 50]
    keep = np.setdiff1d(np.arange(N_POINT), excluded)
    f_mass = p[excluded].sum()
    a = evolve_file(_write(tmp_path / "a.h5", h, p, status=status), tmp_path / "ea.h5", grid=96)
    b = evolve_file(_write(tmp_path / "b.h5", h[:, keep], p[keep] / p[keep].sum()), tmp_path / "eb.h5", grid=96)
    assert a.points_excluded == [5] and b.points_excluded == [0]
    assert a.probability_lost[0] == pytest.approx(f_mass, rel=1e-12)
    with h5py.File(tmp_path / "ea.h5") as f:
        assert f["probability_lost"][0] == pytest.approx(f_mass, rel=1e-12)
        assert f["failed_count"][0] == 5
        np.testing.assert_array_equal(f["point_used"][0, excluded], 0)
        reasons = f["point_reason"].asstr()[()]
        assert reasons[0, 50] == "not run" and all(reasons[0, k] for k in failed) and not reasons[0, 0]
        assert "exceedance" in f.attrs["failure_treatment"]
    for name in a.indices:
        da, db = load_index(tmp_path / "ea.h5", name), load_index(tmp_path / "eb.h5", name)
        # renormalising in a different order changes P_k in the last bit only: rtol 1e-10
        for key in ("pdf", "reliability", "extreme_pdf", "first_passage_reliability"):
            np.testing.assert_allclose(da[key], (1.0 - f_mass) * db[key], rtol=1e-10, atol=1e-12, err_msg=f"{name}/{key}")
        assert a.first_passage[name][0] <= (1.0 - f_mass) + 1e-12
    # quantile curves: levels above 1 - f_mass (0.954, 0.997 here) lie in the failed mass
    with h5py.File(tmp_path / "ea.h5") as f:
        lv = f["level"][()]
        q = f["indices/derailment_left/quantile_upper"][0]
        assert f_mass > 1 - 0.954
        assert np.all(np.isinf(q[lv > 1 - f_mass])) and np.all(np.isfinite(q[lv < 1 - f_mass]))


def test_failed_samples_monte_carlo_reliability_is_the_exact_weighted_count(tmp_path):
    """Monte Carlo mode: R(s) = sum over finished samples of P_k 1[safe_k(s)], failed ones add
    nothing (closed form, exact to round-off)."""
    h = _histories(seed=4)
    p = np.full(N_POINT, 1.0 / N_POINT)
    status = np.ones((1, N_POINT), dtype=np.int8)
    status[0, [1, 2, 7]] = 2
    src = _write(tmp_path / "h.h5", h, p, status=status, sampling_method="mc")
    s = evolve_file(src, tmp_path / "e.h5", grid=64, indices=["derailment_left"])
    ok = status[0] == 1
    d = load_index(tmp_path / "e.h5", "derailment_left")
    expected = (p[ok, None] * (h[0, ok, 2] <= 0.15)).sum(axis=0)
    np.testing.assert_allclose(d["reliability"][0], expected, rtol=1e-12, atol=1e-15)
    fp = p[ok] @ (h[0, ok, 2].max(axis=1) <= 0.15)
    assert s.first_passage["derailment_left"][0] == pytest.approx(fp, rel=1e-12)


def test_monte_carlo_mode_is_automatic_and_has_bands(tmp_path):
    h = _histories(seed=5)
    src = _write(tmp_path / "h.h5", h, sampling_method="mc")
    s = evolve_file(src, tmp_path / "e.h5", grid=64, indices=["derailment_left", "carbody_acc_lateral"])
    assert s.method == "mc"
    d = load_index(tmp_path / "e.h5", "derailment_left")
    assert d["root_attrs"]["method"] == "mc"
    # empirical reliability P(X <= 0.15) counted directly
    direct = np.mean(h[0, :, 2] <= 0.15, axis=0)
    np.testing.assert_allclose(d["reliability"][0], direct, atol=1e-12)
    assert np.all(d["reliability_low"][0] <= d["reliability"][0]) and np.all(d["reliability"][0] <= d["reliability_high"][0])
    assert d["cdf_band"][0] == pytest.approx(np.sqrt(np.log(2 / 0.05) / (2 * N_POINT)))
    w = h[0, :, 2].max(axis=1)
    assert d["first_passage_reliability"][0] == pytest.approx(np.mean(w <= 0.15))
    # two-sided lateral acceleration [-1, 1]: W = max |X| / 1
    lat = load_index(tmp_path / "e.h5", "carbody_acc_lateral")
    assert lat["first_passage_reliability"][0] == pytest.approx(np.mean(np.abs(h[0, :, 6]).max(axis=1) <= 1.0))
    # forced PDEM on the same file agrees within the Monte Carlo band
    evolve_file(src, tmp_path / "p.h5", grid=128, method="pdem", indices=["derailment_left"])
    pd = load_index(tmp_path / "p.h5", "derailment_left")
    assert np.max(np.abs(pd["reliability"][0] - d["reliability"][0])) < 3 * d["cdf_band"][0]


def test_index_selection_and_errors(tmp_path):
    chans = [Channel("x", "m", limit_kind="absolute", limit_upper=1.0), Channel("y", "m", limit_kind="lower", limit_lower=-0.5)]
    h = _histories()[:, :, :2]
    src = write_histories(tmp_path / "h.h5", histories=h, probability=np.full(N_POINT, 1 / N_POINT), channels=chans, positions=POS)
    s = evolve_file(src, tmp_path / "e.h5", grid=32)
    assert s.indices == ["x", "y"]  # none of the paper's seven: every channel
    with pytest.raises(ConfigError, match="unknown channel"):
        evolve_file(src, tmp_path / "e2.h5", indices=["z"])
    with pytest.raises(ConfigError, match="levels"):
        evolve_file(src, tmp_path / "e2.h5", levels=[0.5, 1.2])
    with pytest.raises(ConfigError, match="limiter"):
        evolve_file(src, tmp_path / "e2.h5", limiter="fancy")
    before = (tmp_path / "e.h5").read_bytes()
    with pytest.raises(StoreError, match="exists"):
        evolve_file(src, tmp_path / "e.h5")
    assert (tmp_path / "e.h5").read_bytes() == before
    incomplete = write_histories(tmp_path / "i.h5", histories=h, probability=np.full(N_POINT, 1 / N_POINT),
                                 channels=chans, positions=POS, complete=False)  # fmt: skip
    with pytest.raises(StoreError, match="incomplete"):
        evolve_file(incomplete, tmp_path / "e3.h5")
    with pytest.raises(StoreError, match="expected a histories file"):
        evolve_file(tmp_path / "e.h5", tmp_path / "e4.h5")
    assert not (tmp_path / "e3.h5").exists() and not (tmp_path / "e4.h5").exists()


def test_results_do_not_depend_on_jobs(tmp_path):
    src = _write(tmp_path / "h.h5", _histories(n_speed=2, n_point=150))
    evolve_file(src, tmp_path / "a.h5", grid=64, jobs=1)
    evolve_file(src, tmp_path / "b.h5", grid=64, jobs=2)
    for name in ("derailment_left", "carbody_acc_vertical"):
        da, db = load_index(tmp_path / "a.h5", name), load_index(tmp_path / "b.h5", name)
        np.testing.assert_array_equal(da["pdf"], db["pdf"])
        np.testing.assert_array_equal(da["extreme_cdf"], db["extreme_cdf"])


def test_each_speed_is_evolved_on_its_own(tmp_path):
    # evolve_file works one (speed, index) at a time; a speed's results must equal those of a
    # file holding only that speed, and a speed with no usable sample stays NaN in every
    # result (only the file's fill value, nothing computed) while the others are complete
    h = _histories(seed=5, n_speed=3, n_point=80)
    h[2, 7, 4, 30] = np.nan  # non-finite in one channel only: the sample is dropped everywhere
    status = np.ones((3, 80), dtype=np.int8)
    status[1] = 2  # every sample of the middle speed failed
    speeds = [70.0, 80.0, 90.0]
    summary = evolve_file(_write(tmp_path / "all.h5", h, status=status, speeds=speeds),
                          tmp_path / "e_all.h5", grid=64, jobs=2)
    assert summary.points_used == [80, 0, 79]
    for s in (0, 2):
        keep = np.arange(80) if s == 0 else np.setdiff1d(np.arange(80), [7])
        alone = _write(tmp_path / f"s{s}.h5", h[s : s + 1, keep], speeds=[speeds[s]])
        evolve_file(alone, tmp_path / f"e{s}.h5", grid=64)
        for name in ("load_reduction_left", "wheelset_lateral_force"):
            da, db = load_index(tmp_path / "e_all.h5", name), load_index(tmp_path / f"e{s}.h5", name)
            for key in ("pdf", "mean", "reliability", "extreme_cdf", "first_passage_reliability"):
                if s == 0:  # same points, same probabilities: the same numbers
                    np.testing.assert_array_equal(da[key][s], db[key][0], err_msg=f"{s}/{name}/{key}")
                else:  # P_k renormalised from 80 or given for 79 points: last-bit differences;
                    # the dropped sample's 1/80 counts as exceedance (the mean is that of the
                    # finished samples)
                    scale = 1.0 if key == "mean" else 1.0 - 1.0 / 80
                    np.testing.assert_allclose(da[key][s], scale * db[key][0], rtol=1e-12, atol=1e-12,
                                               err_msg=f"{s}/{name}/{key}")
    for name in summary.indices:
        d = load_index(tmp_path / "e_all.h5", name)
        for key in ("pdf", "mean", "reliability", "extreme_pdf", "first_passage_reliability"):
            assert np.all(np.isnan(d[key][1])), f"{name}/{key}"
        assert d["substeps"][1] == 0


def test_a_histories_file_written_with_plain_h5py_to_the_readme_contract_is_evolved_and_reported(tmp_path):
    """The README's 'histories file from another solver': the required datasets and attributes
    only, no scenario, provenance or checksums, NaN extremes; Monte Carlo by sampling_method."""
    from vtsafety.report import build_report

    rng = np.random.default_rng(0)
    n_p, n_x = 50, 21
    h = 0.1 * rng.normal(size=(1, n_p, 2, n_x))
    path = tmp_path / "other-solver.h5"
    with h5py.File(path, "w") as f:
        f.attrs.update(vts_kind="histories", vts_format=2, complete=True, sampling_method="mc")
        text = h5py.string_dtype()
        f["speed"], f["point"], f["position"] = np.array([350 / 3.6]), np.arange(n_p), np.linspace(0.0, 20.0, n_x)
        f["channel"] = np.array(["derailment_left", "carbody_acc_lateral"], dtype=text)
        f["histories"] = h
        f["extreme_max"] = f["extreme_min"] = np.full((1, n_p, 2), np.nan)
        f["probability"], f["status"] = np.full(n_p, 1 / n_p), np.ones((1, n_p), np.int8)
        f["channel_units"] = np.array(["1", "m/s^2"], dtype=text)
        f["limit_kind"] = np.array(["upper", "absolute"], dtype=text)
        f["limit_upper"], f["limit_lower"] = np.array([0.8, 2.5]), np.array([np.nan, np.nan])
    summary = evolve_file(path, tmp_path / "e.h5")
    assert summary.method == "mc" and summary.points_used == [n_p]
    # the extremes were NaN: taken from the histories, so the Monte Carlo extreme CDF is theirs
    with h5py.File(tmp_path / "e.h5", "r") as f:
        w = f["indices/derailment_left/extreme_quantile"][0]
        levels = f["level"][()]
    top = np.sort(h[0, :, 0].max(axis=1))
    assert w[-1] == top[int(np.ceil(levels[-1] * n_p)) - 1]
    rep = build_report(tmp_path / "e.h5", tmp_path / "rep", plots=False)
    assert (rep / "summary.json").exists()
