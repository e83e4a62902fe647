"""``vts contact`` end to end."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from vtsafety.cli.main import app

runner = CliRunner()


def _json(args):
    result = runner.invoke(app, ["contact", "--json", *args])
    assert result.exit_code == 0, result.output
    line = [ln for ln in result.stdout.splitlines() if ln.startswith("{")][-1]
    return json.loads(line)


def test_default_pair_is_sensible():
    # up to 5 mm: the tread (the flank's balance: tests/test_contact_conformal.py)
    doc = _json(["--y-max", "5", "--step", "0.5"])
    names = [c["name"] for c in doc["columns"]]
    units = {c["name"]: c["unit"] for c in doc["columns"]}
    assert units["delta_r"] == "mm" and units["y"] == "mm" and units["N_left"] == "kN"
    rows = np.array([[np.nan if v is None else v for v in r] for r in doc["rows"]])  # null: no second point
    y = rows[:, names.index("y")]
    dr = rows[:, names.index("delta_r")]
    i0 = int(np.argmin(np.abs(y)))
    assert abs(dr[i0]) < 1e-9  # zero at zero shift
    pos = y >= 0
    assert np.all(np.diff(dr[pos]) >= -1e-9)  # monotone rise
    assert np.allclose(dr, -dr[::-1], atol=1e-9)  # antisymmetric
    # the axle load is carried, by every point of the two wheels (Fz_sum is their vertical sum)
    assert all(doc["converged"]) and doc["unconverged_rows"] == 0
    np.testing.assert_allclose(rows[:, names.index("Fz_sum")], 140.0, rtol=1e-6)
    n_total = sum(np.nan_to_num(rows[:, names.index(n)]) for n in ("N_left", "N_right", "N2_left", "N2_right"))
    assert np.all(n_total > 140.0 * 0.98)
    assert 0.0 < doc["equivalent_conicity"] < 1.0


def test_cone_conicity_equals_taper():
    doc = _json(["--wheel", "cone:1/40", "--rail", "circle:0.3", "--cant", "0", "--gauge-depth", "1",
                 "--y-max", "4", "--step", "1"])
    # kinematic-wavelength conicity of a cone: the taper, plus the roll effect lambda (R + r0)/b
    # of a round rail head (about 2.5 % here)
    assert doc["equivalent_conicity"] == pytest.approx(1 / 40, rel=0.04)


def test_csv_and_plot(tmp_path):
    out = tmp_path / "c.csv"
    png = tmp_path / "c.png"
    result = runner.invoke(app, ["contact", "--wheel", "S1002", "--rail", "60E1", "--gauge-depth", "14",
                                 "--back-to-back", "1360", "--y-max", "8", "--step", "1",
                                 "--csv", str(out), "--plot", str(png)])
    assert result.exit_code == 0, result.output
    lines = [ln for ln in out.read_text().splitlines() if not ln.startswith("#")]
    rows = list(csv.reader(lines))
    assert rows[0][0] == "y_mm" and "delta_r_mm" in rows[0] and "angle_left_deg" in rows[0]
    assert len(rows) == 1 + 17
    assert png.stat().st_size > 1000
    assert "S1002" in result.stdout  # the table goes to stdout


def test_the_plot_marks_the_second_points_of_multi_point_contact(tmp_path):
    # the default pair has two points on the flange from about 8.7 mm (tests/test_contact_points.py);
    # matplotlib's SVG keeps each text as a comment beside its glyph paths
    for points, expected in (("multi", True), ("single", False)):
        svg = tmp_path / f"{points}.svg"
        result = runner.invoke(app, ["contact", "--points", points, "--y-max", "9.5", "--step", "0.5",
                                     "--plot", str(svg)])
        assert result.exit_code == 0, result.output
        assert ("second point" in svg.read_text()) is expected


def test_bad_options_exit_2(tmp_path):
    result = runner.invoke(app, ["contact", "--wheel", "nope"])
    assert result.exit_code == 2
    result = runner.invoke(app, ["contact", "--cant", "x/y"])
    assert result.exit_code == 2


MBENCH = ["--wheel", "tests/data/reference/profiles/MBench_S1002_v3.prw",
          "--rail", "tests/data/reference/profiles/MBench_UIC60_v3.prr", "--cant", "0",
          "--back-to-back", "1360", "--axle-load", "20", "--y-max", "9", "--step", "0.5"]


def test_unbalanced_loaded_solve_is_flagged_never_printed_as_a_result(repo_root, monkeypatch):
    """Manchester A-2.2 pair (S1002 / UIC60, 20 kN) with Hertz ellipses on the flank too
    (``--flank hertz``): between 6.5 and 7.5 mm the deepest point jumps along the flank and the
    loaded force balance has no solution (the summed wheel load reached 22-195 kN instead of
    20 kN).  Those rows carry status 8, converged = false and no values; every other row carries
    the axle load."""
    monkeypatch.chdir(repo_root)
    doc = _json(MBENCH + ["--flank", "hertz"])
    assert doc["flank"] == "hertz"
    names = [c["name"] for c in doc["columns"]]
    rows = np.array([[np.nan if v is None else v for v in r] for r in doc["rows"]])
    y = rows[:, names.index("y")]
    conv = np.array(doc["converged"])
    bad = (np.abs(y) >= 6.5 - 1e-9) & (np.abs(y) <= 7.5 + 1e-9)
    np.testing.assert_array_equal(~conv, bad)
    assert doc["unconverged_rows"] == int(bad.sum()) == 6
    assert all(doc["status"][i] == 8 for i in np.flatnonzero(bad))
    assert np.all(np.isnan(rows[bad][:, names.index("delta_r")]))
    assert np.all(np.isnan(rows[bad][:, names.index("N_left")]))
    fz = rows[:, names.index("Fz_sum")]
    np.testing.assert_allclose(fz[conv], 20.0, rtol=1e-6)  # the balance tolerance
    assert np.all(np.abs(fz[bad] - 20.0) > 1.0)  # why they are flagged


def test_the_conformal_flank_balances_every_shift_of_the_benchmark_pair(repo_root, monkeypatch):
    """The same pair with the default conformal flank patch (vtsafety.contact.conformal): the
    balance is met at every shift, 6.5-7.5 mm included, with the axle load carried."""
    monkeypatch.chdir(repo_root)
    doc = _json(MBENCH)
    assert doc["flank"] == "conformal" and doc["unconverged_rows"] == 0 and all(doc["converged"])
    names = [c["name"] for c in doc["columns"]]
    rows = np.array([[np.nan if v is None else v for v in r] for r in doc["rows"]])
    np.testing.assert_allclose(rows[:, names.index("Fz_sum")], 20.0, rtol=1e-6)
    y = rows[:, names.index("y")]
    angle = rows[:, names.index("angle_left")]
    # the flange carries the load there: contact angles of the flank, not the tread's
    assert np.all(angle[(y >= 6.5) & (y <= 7.5)] > 30.0)


def test_yaw_mirror_symmetry(repo_root, monkeypatch):
    """A symmetric pair seen in a mirror: shift y with yaw psi equals shift -y with yaw -psi,
    left and right exchanged, so Δr(y, psi) = -Δr(-y, -psi); and a yaw changes the result."""
    monkeypatch.chdir(repo_root)
    args = ["--y-max", "4", "--step", "1"]
    plus = _json(args + ["--yaw", "8"])
    minus = _json(args + ["--yaw", "-8"])
    zero = _json(args)
    names = [c["name"] for c in plus["columns"]]
    k = names.index("delta_r")
    dp = np.array([r[k] for r in plus["rows"]])
    dm = np.array([r[k] for r in minus["rows"]])
    d0 = np.array([r[k] for r in zero["rows"]])
    assert plus["yaw_rad"] == pytest.approx(8e-3)
    np.testing.assert_allclose(dp, -dm[::-1], atol=1e-6)
    yl = names.index("yw_left")
    assert np.max(np.abs(np.array([r[yl] for r in plus["rows"]]) - np.array([r[yl] for r in zero["rows"]]))) > 1e-3
    assert np.isfinite(d0).all()


def _profile(tmp_path, name, rows):
    path = tmp_path / name
    path.write_text("y_mm,z_mm\n" + "".join(f"{y},{z}\n" for y, z in rows))
    return path


def _good_wheel():
    y = np.linspace(-60.0, 60.0, 61)
    z = 0.025 * y + np.where(y < -45.0, (y + 45.0) ** 2 * 0.12, 0.0)  # 1:40 cone with a flange
    return list(zip(y, z))


@pytest.mark.parametrize("what,edit,expected", [
    ("nan", lambda r: r[:10] + [(float("nan"), 1.0)] + r[11:], "point 11 is not a finite number"),
    ("huge", lambda r: r[:5] + [(r[5][0], 1e300)] + r[6:], "point 6 lies"),
    ("swapped", lambda r: [(z, y) for y, z in r], "columns swapped"),
    ("loop", lambda r: r[:2] + [r[5], r[3], r[4], r[2]] + r[6:], "crosses itself"),  # two flange points swapped
])
def test_impossible_profiles_are_refused_with_a_located_message(tmp_path, what, edit, expected):
    rows = _good_wheel()
    good = _profile(tmp_path, "good.csv", rows)
    result = runner.invoke(app, ["contact", "--wheel", str(good), "--y-max", "2", "--step", "1", "--json"])
    assert result.exit_code == 0, result.output  # the unedited profile is accepted
    bad = _profile(tmp_path, f"{what}.csv", edit(list(rows)))
    result = runner.invoke(app, ["contact", "--wheel", str(bad), "--y-max", "2", "--step", "1", "--json"])
    assert result.exit_code == 2, result.output
    assert expected in result.output and str(bad) in result.output
