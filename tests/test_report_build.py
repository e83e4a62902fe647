"""vts report: sections, figures, tables against evolution.h5, summary.json schema, output safety, errors.

Input chain: synthetic histories (tests/_histories_factory.py) -> evolve_file -> evolution.h5 ->
build_report.  Nothing here runs the vehicle-track solver.
"""

from __future__ import annotations

import csv
import json
import math
import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest
from _histories_factory import Channel, write_histories
from typer.testing import CliRunner

from vtsafety.cli.main import app
from vtsafety.errors import ConfigError, StoreError
from vtsafety.pdem import evolve_file
from vtsafety.report import build_report, schema_path
from vtsafety.report.render import SECTIONS

jsonschema = pytest.importorskip("jsonschema")

SPEEDS_KMH = (300.0, 350.0)
CHANNELS = (
    Channel("derailment_left", "1", "Derailment coefficient, left", "upper", 0.8),
    Channel("carbody_acc_lateral", "m/s^2", "Car-body lateral acceleration", "two_sided", 1.0, -1.0),
    Channel("load_reduction_left", "1", "Wheel load reduction rate, left", "lower", math.nan, -0.2),
)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _histories(n_point: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """float64[speed, point, channel, position] random-amplitude harmonics, and positions [m]."""
    s = np.linspace(0.0, 20.0, 41)
    amp = rng.normal(0.3, 0.08, n_point)
    phase = rng.uniform(0.0, 2 * np.pi, n_point)
    h = np.empty((len(SPEEDS_KMH), n_point, len(CHANNELS), s.size))
    for k, v in enumerate(SPEEDS_KMH):
        f = v / 300.0
        h[k, :, 0] = f * amp[:, None] + 0.05 * np.sin(s[None] / 3 + phase[:, None])
        h[k, :, 1] = 1.2 * f * amp[:, None] * np.cos(s[None] / 2 + phase[:, None])
        h[k, :, 2] = 0.2 * f * amp[:, None] * np.sin(s[None] / 2.5 + phase[:, None])
    return h, s


def _evolution(tmp: Path, name: str, n_point: int, seed: int, method: str, speeds=SPEEDS_KMH,
               channels=CHANNELS) -> Path:  # fmt: skip
    h, s = _histories(n_point, np.random.default_rng(seed))
    h = h[: len(speeds), :, : len(channels)]
    hist = write_histories(tmp / f"{name}.histories.h5", histories=h, probability=np.full(n_point, 1.0 / n_point),
                           channels=channels, positions=s, speeds=[v / 3.6 for v in speeds],
                           sampling_method="mc" if method == "mc" else "sobol",
                           scenario_yaml="name: synthetic-report\ndescription: report test\n"
                                         "evaluation:\n  required_reliability: 0.99\n")  # fmt: skip
    out = tmp / f"{name}.evolution.h5"
    evolve_file(hist, out, grid=96, pdf_every=4)
    return out


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("report")
    pdem = _evolution(tmp, "pdem", 64, 1, "pdem")
    mc = _evolution(tmp, "mc", 400, 2, "mc")
    report = build_report(pdem, tmp / "report", compare=mc)
    return {"tmp": tmp, "pdem": pdem, "mc": mc, "report": report}


def _summary(report: Path) -> dict:
    return json.loads((report / "summary.json").read_text())


def _validator():
    schema = json.loads(schema_path().read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


# ------------------------------------------------------------------------------- contents


def test_page_has_every_section(files):
    page = (files["report"] / "index.html").read_text()
    for sid, title in SECTIONS:
        if sid in ("line", "sensitivity"):  # tangent track and nothing uncertain here (see their own tests)
            assert f'<section id="{sid}">' not in page
            continue
        assert f'<section id="{sid}">' in page, sid
    # one verdict line per index and speed
    assert page.count('<li class="verdict">') == len(CHANNELS) * len(SPEEDS_KMH)
    # provenance and scenario summary from the file's attributes and scenario_yaml
    with h5py.File(files["pdem"]) as f:
        for key in ("scenario_sha256", "created", "vts_version"):
            assert str(f.attrs[key]) in page
    assert "synthetic-report" in page and "report test" in page


def test_the_page_typesets_units_and_the_files_keep_ascii(files):
    from vtsafety.report.render import verdict_line

    page = (files["report"] / "index.html").read_text()
    acc = [v for v in re.findall(r'<li class="verdict">.*?</li>', page) if "carbody_acc_lateral" in v]
    assert acc and all("m/s²" in v and "m/s^2" not in v for v in acc), acc[:1]
    # summary.json and the terminal's verdict lines keep the files' ASCII units
    summary = json.loads((files["report"] / "summary.json").read_text())
    r = next(r for r in summary["results"] if r["index"] == "carbody_acc_lateral")
    lim = {d["name"]: d["limit"]["text"] for d in summary["indices"]}
    assert "m/s^2" in lim[r["index"]] and "m/s^2" in verdict_line(r, summary, lim[r["index"]])


def test_page_is_offline(files):
    page = (files["report"] / "index.html").read_text()
    for attr in ("src", "href"):
        for link in re.findall(rf'{attr}="([^"]+)"', page):
            assert "://" not in link and not link.startswith("//"), link
            if link.startswith("#"):  # the contents: a section of this page
                assert f'id="{link[1:]}"' in page, link
                continue
            assert (files["report"] / link).is_file(), link


def test_markdown_page_has_every_section(files, tmp_path):
    out = build_report(files["pdem"], tmp_path / "md", fmt="md", plots=False)
    page = (out / "index.md").read_text()
    assert not (out / "index.html").exists()
    for sid, title in SECTIONS:
        if sid not in ("comparison", "line", "sensitivity"):  # no --compare here, tangent track, nothing uncertain
            assert f"## {title}" in page, title
    assert "## Comparison" not in page
    _validator().validate(_summary(out))


def test_a_curved_line_gets_its_section_and_table(files):
    from vtsafety.report.build import line_info
    from vtsafety.report.render import render_html, render_markdown

    summary = _summary(files["report"])
    yaml_text = "line: {curve: {radius: 700 m, cant: 120 mm, transition: 120 m, length: 400 m, start: 30 m}}\n" \
                "solver: {lead_in: 170 m, evaluation_length: 360 m}\n"
    summary["line"] = line_info(yaml_text, [60 / 3.6, 130 / 3.6])
    _validator().validate(summary)
    rows = summary["line"]["speeds"]
    # V^2/R cos(phi) - g sin(phi), sin(phi) = 0.12 / 1.5, and deficiency = a_q s / g
    for r, v in zip(rows, (60 / 3.6, 130 / 3.6)):
        phi = np.arcsin(0.08)
        assert r["unbalanced_acceleration_m_s2"] == pytest.approx(v**2 / 700 * np.cos(phi) - 9.81 * np.sin(phi))
        assert r["cant_deficiency_mm"] == pytest.approx(r["unbalanced_acceleration_m_s2"] * 1500 / 9.81)
    assert rows[0]["cant_deficiency_mm"] < 0 < rows[1]["cant_deficiency_mm"]
    page = render_html(summary, yaml_text)
    assert '<section id="line">' in page and 'href="#line"' in page and "R = 700 m" in page
    md = render_markdown(summary, yaml_text)
    assert "## Line: curve and cant deficiency" in md and f"{rows[1]['cant_deficiency_mm']:.1f}" in md
    assert line_info("name: t\n", [50.0]) is None  # tangent track


def test_every_figure_is_a_valid_image(files):
    from matplotlib import image

    figs = _summary(files["report"])["files"]["plots"]
    kinds = {f["kind"] for f in figs}
    assert kinds == {"pdf_surface", "cdf_section", "mileage", "speed", "compare"}
    n_i, n_s = len(CHANNELS), len(SPEEDS_KMH)
    assert len(figs) == n_i * (3 + 2 * n_s)  # per index: cdf, speed, compare; per speed: pdf, mileage
    for f in figs:
        png = files["report"] / f["png"]
        assert png.read_bytes()[:8] == PNG_SIGNATURE
        img = image.imread(png)
        assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
        root = ET.parse(files["report"] / f["svg"]).getroot()
        assert root.tag.endswith("svg")


def test_summary_validates_against_schema(files):
    v = _validator()
    summary = _summary(files["report"])
    v.validate(summary)
    # the schema can fail: a wrong verdict word and a missing section are rejected
    bad = json.loads(json.dumps(summary))
    bad["results"][0]["verdict"] = "maybe"
    assert not v.is_valid(bad)
    del bad["results"]
    assert not v.is_valid(bad)


def _read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _f(text: str) -> float:
    return math.nan if text == "" else float(text)


def test_tables_agree_with_the_evolution_file(files):
    """CSV and JSON numbers are the evolution file's (written with repr: equal to the last bit,
    except probabilities within 1e-9 of [0, 1] that are clipped onto it)."""
    rep = files["report"]
    with h5py.File(files["pdem"]) as f:
        names = [s.decode() if isinstance(s, bytes) else s for s in f["index"][()]]
        speeds = f["speed"][()] * 3.6
        rmin, rmax = f["reliability_min"][()], f["reliability_max"][()]
        fp = f["first_passage_reliability"][()]
        levels = f["level"][()]
        equant = {n: f[f"indices/{n}/extreme_quantile"][()] for n in names}
    table3 = _read_csv(rep / "tables" / "table3.csv")
    assert len(table3) == 2 * len(speeds)
    for row in table3:
        s = int(np.argmin(np.abs(speeds - float(row["speed_kmh"]))))
        ref = rmin if row["statistic"] == "min" else rmax
        for i, n in enumerate(names):
            assert _f(row[n]) == pytest.approx(ref[s, i], abs=1e-9, nan_ok=True)
    rel = _read_csv(rep / "tables" / "reliability.csv")
    assert len(rel) == len(names) * len(speeds)
    for row in rel:
        s = int(np.argmin(np.abs(speeds - float(row["speed_kmh"]))))
        i = names.index(row["index"])
        assert _f(row["first_passage_reliability"]) == pytest.approx(fp[s, i], abs=1e-9, nan_ok=True)
        assert _f(row["reliability_min"]) == pytest.approx(rmin[s, i], abs=1e-9, nan_ok=True)
    lv = _read_csv(rep / "tables" / "levels.csv")
    for row in lv:
        n, s, p = row["index"], int(np.argmin(np.abs(speeds - float(row["speed_kmh"])))), float(row["probability"])
        kind = next(c.limit_kind for c in CHANNELS if c.name == n)
        g = 1 - p if kind == "lower" else p
        hit = np.flatnonzero(np.isclose(levels, g, rtol=0, atol=1e-12))
        if hit.size:  # stored level: the file's own quantile
            assert _f(row["extreme_value"]) == equant[n][s, hit[0]]
    # the JSON results hold the same numbers
    for r in _summary(rep)["results"]:
        s = int(np.argmin(np.abs(speeds - r["speed_kmh"])))
        i = names.index(r["index"])
        assert r["reliability_max"] == pytest.approx(rmax[s, i], abs=1e-9)
        assert r["first_passage_reliability"] == pytest.approx(fp[s, i], abs=1e-9)


def test_required_reliability_comes_from_the_scenario(files, tmp_path):
    s = _summary(files["report"])
    assert s["required_reliability"] == 0.99 and s["required_reliability_source"] == "scenario"
    out = build_report(files["pdem"], tmp_path / "r", plots=False, required_reliability=0.95)
    s = _summary(out)
    assert s["required_reliability"] == 0.95 and s["required_reliability_source"] == "option"
    with pytest.raises(ConfigError, match="between 0 and 1"):
        build_report(files["pdem"], tmp_path / "r2", plots=False, required_reliability=1.0)


def test_selection_of_indices_and_speeds(files, tmp_path):
    out = build_report(files["pdem"], tmp_path / "sel", plots=False, indices=["carbody_acc_lateral"], speeds=[350])
    s = _summary(out)
    assert [d["name"] for d in s["indices"]] == ["carbody_acc_lateral"]
    assert [r["speed_kmh"] for r in s["results"]] == [pytest.approx(350.0)]
    with pytest.raises(ConfigError, match=r"no index nope \(has: ") as err:
        build_report(files["pdem"], tmp_path / "x1", plots=False, indices=["nope"])
    assert all(c.name in str(err.value) for c in CHANNELS)
    with pytest.raises(ConfigError, match=r"no speed 320 km/h \(has: 300, 350 km/h\)"):
        build_report(files["pdem"], tmp_path / "x2", plots=False, speeds=[320])
    assert not (tmp_path / "x1").exists() and not (tmp_path / "x2").exists()


def test_speed_without_finished_samples_fails_on_the_failed_probability(tmp_path):
    h, s = _histories(32, np.random.default_rng(5))
    status = np.ones((2, 32), dtype=np.int8)
    status[1] = 2  # every sample failed at 350 km/h
    hist = write_histories(tmp_path / "h.h5", histories=h, probability=np.full(32, 1 / 32), channels=CHANNELS,
                           positions=s, speeds=[v / 3.6 for v in SPEEDS_KMH], status=status)  # fmt: skip
    evolve_file(hist, tmp_path / "e.h5", grid=64)
    out = build_report(tmp_path / "e.h5", tmp_path / "r")
    summary = _summary(out)
    _validator().validate(summary)
    at350 = [r for r in summary["results"] if r["speed_kmh"] == pytest.approx(350)]
    # all the probability failed: that decides the verdict (it used to be 'unavailable', which
    # let a failing speed read as missing data)
    assert at350 and all(r["verdict"] == "fail" for r in at350)
    assert all("did not finish carry 1 of the probability" in r["reason"] for r in at350)
    assert summary["overall"]["verdict"] == "fail"
    sp = [x for x in summary["speeds"] if x["speed_kmh"] == 350][0]  # exactly: no 350.00000000000006
    assert sp["failed_samples"] == 32 and sp["failure_reasons"] == [{"reason": "synthetic failure", "count": 32}]
    assert "32 did not finish" in (out / "index.html").read_text()


# ------------------------------------------------------------------------------- comparison


def test_compare_reports_max_cdf_difference(files):
    c = _summary(files["report"])["comparison"]
    assert c["method"] == "mc" and c["points"] == 400
    assert set(c["max_cdf_difference"]) == {ch.name for ch in CHANNELS}
    for r in c["results"]:
        # Both are estimates of one distribution (same generating model, different draws): their
        # sup distance is below the 95 % DKW half-width of the 400-sample MC set (0.068) plus the
        # sampling error of the 64-point set (DKW at 64 points, 0.17): a loose but failing bound.
        assert 0.0 < r["max_cdf_difference"] < r["mc_cdf_band"] + 0.17
    rows = _read_csv(files["report"] / "tables" / "compare.csv")
    assert len(rows) == len(CHANNELS) * len(SPEEDS_KMH)
    assert "Comparison" in (files["report"] / "index.html").read_text()


def test_compare_with_identical_file_gives_zero(files, tmp_path):
    twin = tmp_path / "twin.h5"
    shutil.copy(files["mc"], twin)
    out = build_report(files["mc"], tmp_path / "r", compare=twin, plots=False)
    assert all(r["max_cdf_difference"] == 0.0 for r in _summary(out)["comparison"]["results"])


def test_compare_shifted_monte_carlo_sets(tmp_path):
    """Two MC sets of midpoint-uniform values on [0, 1), the second shifted by delta: the sup
    distance of their CDFs is delta (to one sample, 1/n, plus the linear interpolation of one
    step function between grid nodes: one grid cell of probability, dx * density ~ 1.3/91)."""
    n, delta = 500, 0.1
    u = (np.arange(n) + 0.5) / n
    s = np.array([0.0, 1.0, 2.0])
    ch = (Channel("x", "1", "test", "upper", 2.0),)
    paths = []
    for name, shift in (("a", 0.0), ("b", delta)):
        h = np.repeat((u + shift)[:, None, None], s.size, axis=2)
        hist = write_histories(tmp_path / f"{name}.h.h5", histories=h, probability=np.full(n, 1 / n), channels=ch,
                               positions=s, speeds=[80.0], sampling_method="mc")  # fmt: skip
        evolve_file(hist, tmp_path / f"{name}.e.h5", grid=96)
        paths.append(tmp_path / f"{name}.e.h5")
    out = build_report(paths[0], tmp_path / "r", compare=paths[1], plots=False)
    d = _summary(out)["comparison"]["results"][0]["max_cdf_difference"]
    assert abs(d - delta) <= 1.0 / n + 1.3 / 91


def test_compare_refuses_other_indices_or_speeds(files, tmp_path):
    one_speed = _evolution(tmp_path, "one_speed", 32, 3, "mc", speeds=(300.0,))
    with pytest.raises(StoreError, match=r"lacks speed\(s\) 350 km/h \(it has: 300 km/h\)"):
        build_report(files["pdem"], tmp_path / "r1", compare=one_speed)
    few = _evolution(tmp_path, "few", 32, 3, "mc", channels=CHANNELS[:1])
    with pytest.raises(StoreError, match=r"lacks index\(es\) load_reduction_left, carbody_acc_lateral \(it has: derailment_left\)"):
        build_report(files["pdem"], tmp_path / "r2", compare=few)
    # restricted to what both have, the comparison works
    out = build_report(files["pdem"], tmp_path / "r3", compare=few, indices=["derailment_left"], plots=False)
    assert _summary(out)["comparison"]["results"]
    assert not (tmp_path / "r1").exists() and not (tmp_path / "r2").exists()


# ------------------------------------------------------------------------------- output safety


def test_existing_directory_is_refused_then_replaced_with_force(files, tmp_path):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(StoreError, match="output exists; pass --force"):
        build_report(files["pdem"], out, plots=False)
    assert (out / "keep.txt").read_text() == "mine"
    # --force replaces only a report directory: the user's own files are never deleted
    with pytest.raises(StoreError, match="not a vts report directory"):
        build_report(files["pdem"], out, plots=False, force=True)
    assert (out / "keep.txt").read_text() == "mine"
    (out / "keep.txt").unlink()  # an empty directory may be replaced
    build_report(files["pdem"], out, plots=False, force=True)
    first = (out / "summary.json").read_text()
    build_report(files["pdem"], out, plots=False, force=True)  # and a report directory
    assert (out / "summary.json").read_text() == first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]  # no partial / old directory left


def test_failure_leaves_an_existing_report_untouched(files, tmp_path, monkeypatch):
    out = tmp_path / "rep"
    build_report(files["pdem"], out, plots=False)
    before = (out / "summary.json").read_text()

    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr("vtsafety.report.render.render_html", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        build_report(files["pdem"], out, plots=False, force=True)
    assert (out / "summary.json").read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_missing_matplotlib_is_a_clear_error(files, tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    with pytest.raises(ConfigError, match=r"need matplotlib.*vtsafety\[plot\].*--no-plots"):
        build_report(files["pdem"], tmp_path / "r")
    assert not (tmp_path / "r").exists()
    res = CliRunner().invoke(app, ["report", str(files["pdem"]), "-o", str(tmp_path / "r")])
    assert res.exit_code == 2 and "matplotlib" in res.output
    build_report(files["pdem"], tmp_path / "r", plots=False)  # tables only still work


# ------------------------------------------------------------------------------- CLI


def test_cli_report_prints_verdicts_and_the_directory(files, tmp_path):
    out = tmp_path / "cli"
    res = CliRunner().invoke(app, ["report", str(files["pdem"]), "-o", str(out), "--no-plots", "--format", "md"])
    assert res.exit_code == 0, res.output
    assert str(out) in res.stdout.splitlines()[-1]
    assert "derailment_left at 300 km/h" in res.output and "overall:" in res.output
    assert (out / "index.md").is_file()
    again = CliRunner().invoke(app, ["report", str(files["pdem"]), "-o", str(out)])
    assert again.exit_code == 2 and "--force" in again.output


@pytest.mark.parametrize(
    "args, message",
    [
        (["{missing}"], "no such file"),
        (["{hist}"], "is a histories file, expected a evolution file"),
        (["{pdem}", "--format", "pdf"], "unknown report format 'pdf'"),
        (["{pdem}", "--indices", "nope"], "no index nope"),
        (["{pdem}", "--speeds", "fast"], "not a list of numbers"),
        (["{pdem}", "--compare", "{missing}"], "no such file"),
    ],
)
def test_cli_bad_input_is_one_line_and_exit_2(files, tmp_path, args, message):
    subst = {"missing": str(tmp_path / "absent.h5"), "hist": str(files["tmp"] / "pdem.histories.h5"),
             "pdem": str(files["pdem"])}  # fmt: skip
    argv = ["report"] + [a.format(**subst) for a in args] + ["-o", str(tmp_path / "out"), "--no-plots"]
    res = CliRunner().invoke(app, argv)
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and message in lines[0], res.output
    assert not (tmp_path / "out").exists()


def test_report_states_the_wheel_rail_pairing_with_its_conicity(tmp_path):
    """The report's pairing block comes from the geometry the solver used: its conicity equals
    the contact module's for the stored scenario, and Δr(y) is odd in y (symmetric pair)."""
    from vtsafety.config import scenario_from_text
    from vtsafety.contact.characterise import equivalent_conicity
    from vtsafety.study import contact_model

    h, s = _histories(16, np.random.default_rng(2))
    hist = write_histories(tmp_path / "h.h5", histories=h, probability=np.full(16, 1 / 16), channels=CHANNELS,
                           positions=s, speeds=[v / 3.6 for v in SPEEDS_KMH])  # fmt: skip
    evolve_file(hist, tmp_path / "e.h5", grid=48)
    out = build_report(tmp_path / "e.h5", tmp_path / "r", plots=False)
    summary = _summary(out)
    _validator().validate(summary)
    pair = summary["pairing"]
    with h5py.File(tmp_path / "e.h5") as f:
        scenario = scenario_from_text(f["scenario_yaml"].asstr()[()])
    assert pair["wheel"] == scenario.contact.wheel_profile and pair["back_to_back_mm"] == pytest.approx(scenario.contact.flange_back_distance * 1e3)
    assert pair["contact_points"] == scenario.contact.points
    assert pair["equivalent_conicity_3mm"] == pytest.approx(equivalent_conicity(contact_model(scenario), 0.003), rel=1e-12)
    curve = np.array(pair["rolling_radius_difference_mm"])
    assert curve.shape == (41, 2) and curve[20, 0] == 0.0
    np.testing.assert_allclose(curve[::-1, 1], -curve[:, 1], atol=1e-6)  # Δr(-y) = -Δr(y) [mm]
    assert (out / "tables" / "rolling_radius_difference.csv").read_text().startswith("y_mm,delta_r_mm")
    assert "equivalent conicity (UIC 519, 3 mm)" in (out / "index.html").read_text()


def test_ride_comfort_is_reported_with_its_weighted_statistics(tmp_path):
    # a histories file with known Sperling values: weights 0.1 / 0.2 / 0.3 / 0.4 on W = 2.0 / 2.6 / 2.9 / 3.1

    from _histories_factory import PAPER_CHANNELS

    n_p = 4
    h = np.linspace(0.1, 0.4, n_p)[None, :, None, None] * np.ones((1, n_p, 7, 50))
    src = tmp_path / "h.h5"
    write_histories(src, histories=h, probability=np.array([0.1, 0.2, 0.3, 0.4]), channels=PAPER_CHANNELS,
                    positions=np.arange(50) * 0.25)
    with h5py.File(src, "r+") as f:
        from vtsafety.io.hdf5 import add_dataset

        add_dataset(f, "sperling_vertical", np.array([[2.0, 2.6, 2.9, 3.1]]), units="", dims=("speed", "point"),
                    description="test")
        add_dataset(f, "sperling_lateral", np.array([[1.0, 1.1, 1.2, 1.3]]), units="", dims=("speed", "point"),
                    description="test")
    evolve_file(src, tmp_path / "e.h5", grid=32, method="mc")
    out = tmp_path / "report"
    build_report(tmp_path / "e.h5", out, plots=False)
    ride = json.loads((out / "summary.json").read_text())["ride_comfort"]
    vert = next(r for r in ride if r["direction"] == "vertical")
    assert vert["samples"] == 4 and vert["probability_finished"] == pytest.approx(1.0)
    assert vert["mean"] == pytest.approx(0.1 * 2.0 + 0.2 * 2.6 + 0.3 * 2.9 + 0.4 * 3.1)
    assert vert["median"] == 2.9  # smallest W with F(W) >= 0.5: F(2.6) = 0.3, F(2.9) = 0.6
    assert vert["max"] == 3.1 and vert["grade"] == "fails (W >= 3.0)"
    lat = next(r for r in ride if r["direction"] == "lateral")
    assert lat["grade"] == "excellent"
    assert (out / "tables" / "sperling.csv").read_text().count("\n") == 3
    page = (out / "index.html").read_text()
    assert 'id="ride"' in page and "fails (W &gt;= 3.0)" in page
    assert '<table class="matrix">' in page and 'href="#first-passage"' in page


def test_every_figure_has_its_data_beside_it(files):
    summary = json.loads((files["report"] / "summary.json").read_text())
    figures = summary["files"]["plots"]
    assert figures
    for fg in figures:
        table = files["report"] / fg["csv"]
        rows = list(csv.reader(table.open()))
        assert len(rows) >= 3 and len(rows[0]) >= 2, fg["csv"]
        assert any("[" in h for h in rows[0]), rows[0]  # units in the header
        assert all(len(r) == len(rows[0]) for r in rows[1:])
    page = (files["report"] / "index.html").read_text()
    assert page.count("data (CSV)") == len(figures)


def test_axis_labels_name_the_quantity_with_typeset_units():
    from vtsafety.report.plots import pretty_units, quantity

    assert quantity("derailment_left") == "derailment coefficient Q/P, left"
    assert quantity("wheelset_lateral_force") == "wheelset lateral force H"
    assert pretty_units("m/s^2") == "m/s²"


def test_several_compared_files_give_the_figure_12_layout_and_a_table(files, tmp_path):
    # PDEM of 64 and of 128 points against a Monte Carlo reference given as the report's input
    pdem_128 = _evolution(tmp_path, "pdem128", 128, 3, "pdem")
    out = tmp_path / "fig12"
    res = CliRunner().invoke(app, ["report", str(files["mc"]), "-o", str(out), "--compare",
                                   f"{files['pdem']},{pdem_128}", "-q"])
    assert res.exit_code == 0, res.output
    summary = _summary(out)
    assert [c["points"] for c in summary["comparisons"]] == [64, 128]
    assert summary["comparison"] == summary["comparisons"][0]
    n_idx, n_speed = len(summary["indices"]), len(summary["speeds"])
    rows = list(csv.DictReader((out / "tables" / "compare_all.csv").open()))
    assert len(rows) == 2 * n_idx * n_speed
    # each row is the CDF difference of that file, as its own single comparison gives it
    single = tmp_path / "single"
    build_report(files["mc"], single, compare=pdem_128, plots=False)
    one = {(r["index"], r["speed_kmh"]): r["max_cdf_difference"] for r in _summary(single)["comparison"]["results"]}
    for r in rows:
        if r["points"] == "128":
            assert float(r["max_cdf_difference"]) == pytest.approx(one[(r["index"], float(r["speed_kmh"]))])
    fig12 = [fg for fg in summary["files"]["plots"] if fg["kind"] == "fig12"]
    assert len(fig12) == n_speed and all((out / fg["png"]).is_file() for fg in fig12)
    page = (out / "index.html").read_text()
    assert "paper Fig. 12" in page and "pdem 128 points" in page
    # the same file twice, or the input itself, is refused
    res = CliRunner().invoke(app, ["report", str(files["mc"]), "-o", str(tmp_path / "x"), "--compare",
                                   str(files["pdem"]), "--compare", str(files["pdem"])])
    assert res.exit_code == 2 and "given twice" in res.output


def test_surfaces_are_read_from_the_file_where_used_and_match_it(files):
    from vtsafety.report.data import Surface, read_evolution

    ev = read_evolution(files["pdem"])
    with h5py.File(files["pdem"], "r") as f:
        for name in ev.index_names:
            for key in ("pdf", "cdf"):
                surface = ev.indices[name].arrays[key]
                stored = f[f"indices/{name}/{key}"][()]
                assert isinstance(surface, Surface) and surface.shape == stored.shape
                # the same bits as reading the dataset whole, for the whole, one speed, one section
                assert np.array_equal(np.asarray(surface), stored, equal_nan=True)
                assert np.array_equal(surface[1], stored[1], equal_nan=True)
                assert np.array_equal(surface[0, 3], stored[0, 3], equal_nan=True)


def test_a_surface_of_a_file_replaced_after_reading_is_refused(files, tmp_path):
    from vtsafety.report.data import read_evolution

    path = tmp_path / "e.h5"
    shutil.copy(files["pdem"], path)
    ev = read_evolution(path)
    name = ev.index_names[0]
    first = ev.indices[name].arrays["cdf"][0, 0]
    shutil.copy(files["mc"], path.with_suffix(".new"))
    path.with_suffix(".new").replace(path)  # what an atomic rewrite of the file does
    with pytest.raises(StoreError, match="changed while the report read it"):
        ev.indices[name].arrays["cdf"][0, 0]
    assert first.shape == (ev.indices[name].arrays["x"].shape[1],)


def test_a_pdf_map_with_more_sections_than_pixel_columns_shows_block_means():
    from vtsafety.report.plots import SURFACE_COLUMNS, surface_columns

    rng = np.random.default_rng(3)
    s = np.linspace(100.0, 1100.0, 4001)
    p = rng.random((s.size, 16))
    shown_s, shown_p, k = surface_columns(s, p)
    assert k == 6 and shown_s.size == 667 <= SURFACE_COLUMNS  # ceil(4001 / 800) sections per column
    # each column is its block's mean (the last block holds the remaining 4001 - 666 * 6 = 5)
    assert np.allclose(shown_p[10], p[60:66].mean(axis=0), rtol=1e-14)
    assert np.allclose(shown_p[-1], p[3996:].mean(axis=0), rtol=1e-14)
    assert shown_s[0] == pytest.approx(s[:6].mean(), rel=1e-14)
    # no probability is lost: the columns' densities weighted by block length sum to the whole
    counts = np.append(np.full(666, 6.0), 5.0)
    assert np.allclose((shown_p * counts[:, None]).sum(axis=0), p.sum(axis=0), rtol=1e-12)
    # up to the limit every section is drawn as it is
    few_s, few_p, one = surface_columns(s[:800], p[:800])
    assert one == 1 and np.array_equal(few_s, s[:800])
    assert np.array_equal(few_p, p[:800])


def test_compared_files_of_one_name_are_told_apart_by_their_folder(files, tmp_path):
    # run directories all hold an evolution.h5: the Fig. 12 legend names the folder too
    for d in ("p64a", "p64b"):
        (tmp_path / d).mkdir()
        shutil.copy(files["pdem"], tmp_path / d / "evolution.h5")
    out = build_report(files["mc"], tmp_path / "rep",
                       compare=[tmp_path / "p64a" / "evolution.h5", tmp_path / "p64b" / "evolution.h5"])
    curves = {r["curve"] for r in _read_csv(next((out / "plots").glob("fig12_*.csv")))}
    assert any("p64a/evolution.h5" in c for c in curves) and any("p64b/evolution.h5" in c for c in curves)
    assert any(c.startswith("Monte Carlo (400 samples)") for c in curves)
