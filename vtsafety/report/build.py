"""``build_report``: evolution.h5 (+ optional comparison file) -> a self-contained report directory.

Layout of the directory (documented in ``docs/report-format.md``)::

    DIR/index.html | index.md    the page: summary, provenance, verdicts, tables, figures
    DIR/summary.json             machine-readable summary (schema: vtsafety/report/summary.schema.json)
    DIR/scenario.yaml            the scenario text stored in the evolution file
    DIR/tables/*.csv             table3.csv, reliability.csv, levels.csv, rolling_radius_difference.csv,
                                 compare.csv (with --compare)
    DIR/plots/*.png, *.svg       figures

The directory is written under a unique temporary name beside it (``.DIR.partial-*``) and renamed
onto ``DIR`` at the end, so an existing report is replaced only by a finished one, and ``--force``
replaces only a directory that is a report (never a user's own files).
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from vtsafety.config.units import kmh as to_kmh
from vtsafety.errors import ConfigError, StoreError
from vtsafety.indices import BY_NAME
from vtsafety.report import analysis
from vtsafety.report.data import (
    Evolution,
    check_comparable,
    read_evolution,
    section_row,
    select_indices,
    select_speeds,
)

FORMAT = "vts-report"
FORMAT_VERSION = 1
#: The paper's Fig. 14 probabilities (1, 2 and 3 standard deviations of a normal distribution).
PAPER_LEVELS = (0.683, 0.954, 0.997)
DEFAULT_REQUIRED = 0.997
FORMATS = ("html", "md")


def _num(v) -> float | None:
    """JSON number or null (NaN/inf have no JSON form)."""
    v = float(v)
    return v if math.isfinite(v) else None


def _prob(v) -> float | None:
    """A probability as a JSON number: round-off beyond [0, 1] (sums of weights) is clipped."""
    v = _num(v)
    if v is None:
        return None
    if -analysis.ROUND_OFF <= v < 0.0 or 1.0 < v <= 1.0 + analysis.ROUND_OFF:
        return min(max(v, 0.0), 1.0)
    return v


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "index"


def speed_tag(kmh: float) -> str:
    """File-name tag of a speed: 350 km/h -> ``350kmh``, 97.5 km/h -> ``97p5kmh``."""
    return f"{round(kmh, 3):g}".replace(".", "p").replace("-", "m") + "kmh"


def scenario_info(scenario_yaml: str) -> dict:
    """Name, description and ``evaluation.required_reliability`` of the stored scenario (if any)."""
    import yaml

    try:
        data = yaml.safe_load(scenario_yaml) if scenario_yaml.strip() else {}
    except yaml.YAMLError:
        data = {}
    if not isinstance(data, dict):
        data = {}
    out: dict = {"name": None, "description": None, "required_reliability": None}
    for key in ("name", "description"):
        if data.get(key) is not None:
            out[key] = str(data[key])
    ev = data.get("evaluation")
    if isinstance(ev, dict) and ev.get("required_reliability") is not None:
        try:
            out["required_reliability"] = float(ev["required_reliability"])
        except (TypeError, ValueError):
            pass
    out["processing"] = processing_info(scenario_yaml)
    out["pairing"] = pairing_info(scenario_yaml) if out["processing"] is not None else None
    return out


def track_discretisation_text(sc) -> str:
    """The track model and its discretisation in words (rail modes, segment, time step)."""
    from vtsafety.track import CONVERGED_MODES_PER_SUPPORT

    t = sc.track
    dt = (f"time step {sc.solver.time_step:g} s" if sc.solver.time_step != "auto" else
          "time step auto (0.6 x the rail integration's stability limit, at most 1e-4 s)")
    if t.model == "rigid":
        return f"rigid track (rails move only with the irregularity); {dt}"
    what = {"slab": "flexible rails on the CRTS II slab track", "rails": "flexible rails on a rigid foundation"}[t.model]
    if t.rail_modes == "converged":
        modes = f"rail modes 'converged' ({CONVERGED_MODES_PER_SUPPORT:g} per fastener support)"
    elif t.rail_modes == "paper":
        modes = "rail modes 'paper' (half the number of supports; underestimates load reduction extremes)"
    else:
        modes = f"{t.rail_modes} rail modes per field"
    seg = (f"{t.window_length:g} m moving segment shifted every {t.window_step:g} m" if t.window_length > 0
           else f"fixed segment with {t.end_margin:g} m end margins")
    return f"{what}; {modes}; {seg}; {dt}"


#: Lateral shifts of the rolling-radius-difference curve in the report [m].
PAIRING_SHIFTS = np.round(np.arange(-10.0, 10.0 + 1e-9, 0.5), 6) * 1e-3


def pairing_info(scenario_yaml: str) -> dict | None:
    """The wheel-rail pairing of the stored scenario, from the same geometry the solver used:
    profiles, gauge, back-to-back, equivalent conicity (UIC 519 kinematic wavelength, 3 mm
    amplitude) and the rolling-radius difference curve.  None when the scenario does not
    validate or has no profile contact (e.g. a foreign file)."""
    from vtsafety.config.loader import scenario_from_text
    from vtsafety.errors import VtsError

    try:
        sc = scenario_from_text(scenario_yaml)
        from vtsafety.contact.characterise import equivalent_conicity, rolling_radius_difference
        from vtsafety.study import contact_model

        cm = contact_model(sc)
        conicity = equivalent_conicity(cm, 0.003)
        curve = [[float(y * 1e3), float(rolling_radius_difference(cm, float(y)) * 1e3)] for y in PAIRING_SHIFTS]
    except (VtsError, ValueError, TypeError, OSError):
        return None
    c = sc.contact
    return {
        "wheel": c.wheel_profile, "rail": c.rail_profile, "rail_cant": float(c.rail_cant),
        "track_gauge_mm": float(c.track_gauge * 1e3), "back_to_back_mm": float(c.flange_back_distance * 1e3),
        "contact_points": c.points,
        "equivalent_conicity_3mm": float(conicity) if math.isfinite(conicity) else None,
        "rolling_radius_difference_mm": curve,
    }


def line_info(scenario_yaml: str, speeds) -> dict | None:
    """The line of a curved scenario: its segments, and per speed the unbalanced lateral
    acceleration and cant deficiency at the car body when the leading wheelset is at the middle
    of the evaluation window (None for tangent track or a scenario that does not validate)."""
    from vtsafety.config.loader import scenario_from_text
    from vtsafety.errors import ConfigError
    from vtsafety.line import evaluate, unbalanced_acceleration
    from vtsafety.study import line_model

    try:
        sc = scenario_from_text(scenario_yaml)
    except (ConfigError, ValueError, TypeError):
        return None
    if not sc.is_curved():
        return None
    line = line_model(sc)
    g = sc.vehicle.geometry
    s_front = sc.solver.lead_in + 0.5 * sc.solver.evaluation_length
    s_car = s_front - (g.half_bogie_distance + g.half_wheelbase)
    at = evaluate(line, np.array([s_car]))
    kappa, phi = float(at["kappa"][0]), float(at["phi"][0])
    start, segs = sc.line.elements()
    rows = []
    for v in speeds:
        aq = float(unbalanced_acceleration(float(v), kappa, phi))
        rows.append({"speed_kmh": float(to_kmh(float(v))), "unbalanced_acceleration_m_s2": aq,
                     "cant_deficiency_mm": aq * line.rail_spacing / 9.81 * 1e3})
    return {
        "start_m": float(start),
        "segments": [{"type": s.type, "length_m": float(s.length), "radius_m": None if s.radius is None else float(s.radius),
                      "direction": s.direction if s.type == "curve" else None,
                      "cant_mm": float(s.cant * 1e3) if s.type == "curve" else None} for s in segs],
        "reference_position_m": float(s_car),
        "radius_m": float(1.0 / abs(kappa)) if kappa != 0.0 else None,
        "cant_mm": float(line.rail_spacing * np.sin(abs(phi)) * 1e3),
        "speeds": rows,
    }  # fmt: skip


def processing_info(scenario_yaml: str) -> dict | None:
    """How the indices were evaluated and stored, in words, from the stored scenario (None if it
    does not validate, e.g. a file written by a foreign tool)."""
    from vtsafety.config.loader import scenario_from_text
    from vtsafety.errors import ConfigError

    try:
        sc = scenario_from_text(scenario_yaml)
    except (ConfigError, ValueError, TypeError):
        return None
    e = sc.evaluation
    dx, lp = sc.solver.output_spacing, e.lowpass
    legacy = "raw" if lp is None else f"{lp:g} Hz low-pass"
    force = f"{e.force_lowpass:g} Hz low-pass" if e.force_lowpass != "none" else legacy
    acc = f"{e.acc_band[0]:g}-{e.acc_band[1]:g} Hz band-pass" if e.acc_band != "none" else legacy
    window = f"{e.sliding_window:g} m trailing sliding mean of Q/P and H" if e.sliding_window > 0 else "no sliding mean"
    points = {"centre": "the reference floor point (car centre by default)",
              "bogies": "the floor above each bogie centre, 1 m left of the centre line",
              "all": "the car centre and the floor above each bogie centre"}[e.carbody_points]
    evaluation = (f"at every time step: wheel-rail forces {force}, {window}; car-body accelerations {acc}, "
                  f"largest magnitude over {points}")
    bands = ", ".join(f"{0.4 * v / dx:.0f} Hz at {v * 3.6:.0f} km/h" for v in sc.operation.speeds)
    return {
        "limit_set": sc.evaluation.limit_set,
        "track": track_discretisation_text(sc),
        "evaluation": evaluation,
        "extremes": "extremes, extreme-value PDFs and first-passage reliabilities: from the evaluated "
                    "signals at every time step of the evaluation window",
        "storage": f"histories stored every {dx:g} m after an anti-alias low-pass at 0.4 x speed / spacing ({bands})",
        "instantaneous": "instantaneous PDFs, quantile curves and mileage-wise reliabilities (Table 3 minima): "
                         "from the stored histories, i.e. band-limited as stored",
    }


def _check_required(value: float, source: str) -> float:
    value = float(value)
    if not (0.0 < value < 1.0):
        raise ConfigError(f"[{source}] required reliability must lie strictly between 0 and 1 (got {value:g})")
    return value


def _plan(ev: Evolution, names: Sequence[str], speed_rows: Sequence[int], required: float, section: int,
          req_source: str, scen: dict) -> dict:  # fmt: skip
    """The summary (as written to summary.json) of the main file."""
    kmh = to_kmh(ev.speed)
    results = []
    probs = sorted(set(PAPER_LEVELS) | {required})
    for name in names:
        d = ev.indices[name]
        i = ev.index_names.index(name)
        a = d.arrays
        for s in speed_rows:
            fp = float(ev.first_passage[s, i])
            decisive, note = analysis.decisive_reliability(fp, float(ev.reliability_min[s, i]))
            vd = analysis.verdict(decisive, required, d.limit_kind, int(ev.points_used[s]))
            if note and vd.verdict in (analysis.PASS, analysis.FAIL):
                vd = analysis.Verdict(vd.verdict, note)
            lost = float(ev.probability_lost[s])
            if d.limit_kind != "none" and 1.0 - lost < required - analysis.ROUND_OFF:
                # decided by the failed samples alone, whatever the finished ones did (also when
                # none finished and the file holds no reliability)
                vd = analysis.Verdict(analysis.FAIL, f"samples that did not finish carry {lost:.4g} of the "
                                      f"probability, more than 1 - required = {1.0 - required:.4g}")
            elif lost > 0 and not ev.failures_counted and vd.verdict == analysis.PASS:
                vd = analysis.Verdict(analysis.UNAVAILABLE, "an older evolution file that renormalised away "
                                      f"failed samples ({lost:.4g} of the probability); re-run vts evolve")

            levels = []
            for p in probs:
                w = analysis.extreme_at(p, d.limit_kind, a["extreme_x"][s], a["extreme_cdf"][s], ev.level,
                                        a["extreme_quantile"][s])  # fmt: skip
                levels.append({"probability": p, "value": _num(w)})
            w_req = next(lv["value"] for lv in levels if lv["probability"] == required)
            results.append({
                "index": name, "speed_m_s": float(ev.speed[s]), "speed_kmh": float(kmh[s]),
                "reliability_min": _prob(ev.reliability_min[s, i]),
                "reliability_max": _prob(ev.reliability_max[s, i]),
                "first_passage_reliability": _prob(fp),
                "first_passage_low": _prob(a["first_passage_low"][s]),
                "first_passage_high": _prob(a["first_passage_high"][s]),
                "verdict_reliability": _prob(decisive),
                "extreme_at_required": w_req, "extreme_limit": _num(d.extreme_limit()),
                "extreme_units": d.extreme_units, "levels": levels,
                "verdict": vd.verdict, "reason": vd.reason,
            })  # fmt: skip
    verdicts = [r["verdict"] for r in results]
    failed = [f"{r['index']} at {r['speed_kmh']:g} km/h" for r in results if r["verdict"] == analysis.FAIL]
    if failed:
        overall = analysis.FAIL
    elif analysis.UNAVAILABLE in verdicts:
        overall = "incomplete"
    elif analysis.PASS in verdicts:
        overall = analysis.PASS
    else:
        overall = analysis.NO_LIMIT
    prov_keys = ("vts_version", "created", "host", "scenario_sha256", "seed", "method", "limiter", "cfl",
                 "grid_nodes", "grid_margin", "confidence", "sampling_method", "samples_sha256", "source_file",
                 "source_vts_version", "source_created", "source_host", "source_scenario_sha256", "source_seed")  # fmt: skip
    provenance = {}
    for k in prov_keys:
        if k in ev.attrs:
            v = ev.attrs[k]
            provenance[k] = v.item() if isinstance(v, np.generic) else v
            if isinstance(provenance[k], float) and not math.isfinite(provenance[k]):
                provenance[k] = None
            elif not isinstance(provenance[k], (str, int, float, bool)) and provenance[k] is not None:
                provenance[k] = str(provenance[k])
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "source": {"path": str(ev.path), "method": ev.method, "points": ev.n_point},
        "provenance": provenance,
        "scenario": {"name": scen["name"], "description": scen["description"]},
        "processing": scen.get("processing"),
        "pairing": scen.get("pairing"),
        "required_reliability": required,
        "required_reliability_source": req_source,
        "verdict_basis": "first_passage",
        "section_position_m": float(ev.pdf_position[section]),
        "speeds": [
            {"speed_m_s": float(ev.speed[s]), "speed_kmh": float(kmh[s]), "points_used": int(ev.points_used[s]),
             "points_total": ev.n_point, "probability_lost": _prob(ev.probability_lost[s]),
             "failed_samples": int(ev.n_point - ev.points_used[s]),
             "failure_reasons": [{"reason": r, "count": c} for r, c in sorted(ev.failed_reasons[s].items())],
             "failures_counted_as_exceedance": bool(ev.failures_counted)}
            for s in speed_rows
        ],  # fmt: skip
        "indices": [
            {"name": n, "units": ev.indices[n].units, "description": ev.indices[n].description,
             "limit": {"kind": ev.indices[n].limit_kind, "lower": _num(ev.indices[n].limit_lower),
                       "upper": _num(ev.indices[n].limit_upper), "text": ev.indices[n].limit_text()},
             "extreme_units": ev.indices[n].extreme_units,
             "extreme_definition": ev.indices[n].extreme_definition}
            for n in names
        ],  # fmt: skip
        "results": results,
        "overall": {"verdict": overall, "failed": failed},
        "ride_comfort": _ride_comfort(ev, speed_rows),
        "sensitivity": _sensitivity(ev, names, speed_rows),
        "line": line_info(ev.scenario_yaml, [ev.speed[s] for s in speed_rows]),
        "comparison": None,
        "files": {},
    }


def _sensitivity(ev: Evolution, names: Sequence[str], speed_rows: Sequence[int]) -> dict | None:
    """The sensitivity section of the summary: the parameters (distribution, source, sample range),
    the equivalent conicity range the samples cover, per index and speed each parameter's
    first-order indices and conditional reliabilities, and the parameter that decides most."""
    sd = ev.sensitivity
    if sd is None:
        return None
    from vtsafety.config.loader import scenario_from_text
    from vtsafety.errors import VtsError

    try:
        unc = scenario_from_text(ev.scenario_yaml).uncertain
        declared = {p.path: p for p in unc.parameters} if unc is not None else {}
    except (VtsError, ValueError, TypeError, OSError):
        declared = {}
    kmh = to_kmh(ev.speed)
    params = []
    for j, pname in enumerate(sd["parameter"]):
        v = sd["parameter_value"][:, j]
        d = declared.get(pname)
        dist = None
        if d is not None:
            spec = d.distribution_spec()
            dist = {"kind": spec.kind, "mean": _num(spec.mean), "std": _num(spec.std), "low": _num(spec.low),
                    "high": _num(spec.high)}
        params.append({"name": pname, "units": sd["parameter_units"][j], "sample_min": _num(np.min(v)),
                       "sample_max": _num(np.max(v)), "distribution": dist,
                       "source": (d.source or "not given") if d is not None else
                       ("derived: each sample's wheel-rail pair" if pname == "equivalent_conicity"
                        else "not available (the stored scenario does not validate here)")})
    results, decisive = [], []
    for name in names:
        i = ev.index_names.index(name)
        for s in speed_rows:
            rows = []
            for j, pname in enumerate(sd["parameter"]):
                e = sd["bin_edges"][i, s, j]
                bins = [{"low": _num(e[b]), "high": _num(e[b + 1]), "probability": _prob(sd["bin_probability"][i, s, j, b]),
                         "reliability": _prob(sd["bin_reliability"][i, s, j, b]), "samples": int(sd["bin_count"][i, s, j, b])}
                        for b in range(sd["bin_probability"].shape[-1])]
                rows.append({"index": name, "speed_kmh": float(kmh[s]), "parameter": pname,
                             "first_order_extreme": _num(sd["first_order_extreme"][i, s, j]),
                             "first_order_exceedance": _num(sd["first_order_exceedance"][i, s, j]), "bins": bins})
            results += rows

            def key(r):  # the exceedance index where anything exceeds, else the extreme value's
                e_, w_ = r["first_order_exceedance"], r["first_order_extreme"]
                return (e_ is not None, e_ if e_ is not None else (w_ if w_ is not None else -1.0))

            top = max(rows, key=key)
            decisive.append({"index": name, "speed_kmh": float(kmh[s]), "parameter": top["parameter"],
                             "by": "exceedance" if top["first_order_exceedance"] is not None else "extreme value",
                             "first_order": top["first_order_exceedance"] if top["first_order_exceedance"] is not None
                             else top["first_order_extreme"], "bins": top["bins"]})
    from vtsafety.uncertain import noise_level

    # the noise of S(W) grows as samples fail (it is taken over the finished ones): the levels of the
    # speed with the fewest finished samples, and each speed's own for its decisive parameters
    used = {float(kmh[s]): max(2, int(ev.points_used[s])) for s in speed_rows}
    floor, threshold = noise_level(min(used.values()))
    for d_ in decisive:
        d_["separable"] = d_["first_order"] is not None and d_["first_order"] > noise_level(used[d_["speed_kmh"]])[1]
    con = None
    if "equivalent_conicity" in sd["parameter"]:
        v = sd["parameter_value"][:, sd["parameter"].index("equivalent_conicity")]
        con = [_num(np.min(v)), _num(np.max(v))]
    return {"parameters": params, "equivalent_conicity_range": con, "results": results, "decisive": decisive,
            "noise_floor": floor, "noise_threshold": threshold, "estimator": sd["estimator"]}


SPERLING_GRADES = ((2.5, "excellent"), (2.75, "good"), (3.0, "acceptable"))
"""Ride-quality grades of the Sperling index W_z for passenger vehicles (GB/T 5599: excellent below
2.5, good below 2.75, acceptable below 3.0); above, the ride fails the grading."""


def sperling_grade(w: float | None) -> str:
    """The GB/T 5599 grade of a Sperling index value."""
    if w is None or not math.isfinite(w):
        return "n/a"
    for bound, grade in SPERLING_GRADES:
        if w < bound:
            return grade
    return "fails (W >= 3.0)"


def _ride_comfort(ev: Evolution, speed_rows: Sequence[int]) -> list[dict]:
    """Sperling ride index over the samples, per speed and direction: probability-weighted mean,
    median, 99.7 % quantile and maximum of the finished samples (ride comfort is not a safety
    index: unfinished samples are left out, and their probability is stated), graded by its
    maximum (the conservative choice)."""
    from vtsafety.pdem.statistics import empirical_quantiles

    if not ev.ride or ev.point_probability is None:
        return []
    out = []
    kmh = to_kmh(ev.speed)
    for s in speed_rows:
        for name in ("sperling_vertical", "sperling_lateral"):
            if name not in ev.ride:
                continue
            values = ev.ride[name][s]
            ok = np.isfinite(values)
            w = ev.point_probability[ok]
            row = {"speed_kmh": float(kmh[s]), "direction": name.rsplit("_", 1)[-1], "samples": int(ok.sum()),
                   "probability_finished": _prob(float(w.sum()))}
            if ok.any() and w.sum() > 0:
                q50, q997 = empirical_quantiles(values[ok], w, [0.5, 0.997])[:, 0]
                worst = float(values[ok].max())
                row.update(mean=_num(float(np.sum(w * values[ok]) / w.sum())), median=_num(float(q50)),
                           q997=_num(float(q997)), max=_num(worst), grade=sperling_grade(worst))
            else:
                row.update(mean=None, median=None, q997=None, max=None, grade="n/a")
            out.append(row)
    return out


def _comparison(ev: Evolution, other: Evolution, names, speed_rows, other_rows, section: int) -> tuple[dict, int]:
    pos = float(ev.pdf_position[section])
    o_sec = int(np.argmin(np.abs(other.pdf_position - pos)))
    spacing = max(np.max(np.abs(np.diff(ev.pdf_position))) if ev.pdf_position.size > 1 else 0.0,
                  np.max(np.abs(np.diff(other.pdf_position))) if other.pdf_position.size > 1 else 0.0)  # fmt: skip
    if abs(float(other.pdf_position[o_sec]) - pos) > 0.5 * spacing + 1e-9:
        raise StoreError(
            f"{other.path}: comparison file has no PDF position near the section {pos:g} m "
            f"(nearest {float(other.pdf_position[o_sec]):g} m)"
        )
    rows = []
    for name in names:
        a, b = ev.indices[name].arrays, other.indices[name].arrays
        i_a, i_b = ev.index_names.index(name), other.index_names.index(name)
        for s, t in zip(speed_rows, other_rows):
            diff = analysis.cdf_difference(a["x"][s], a["cdf"][s, section], ev.method,
                                           b["x"][t], b["cdf"][t, o_sec], other.method)  # fmt: skip
            band = a["cdf_band"][s] if ev.method == "mc" else b["cdf_band"][t]
            rows.append({
                "index": name, "speed_kmh": to_kmh(ev.speed[s]),
                "max_cdf_difference": _num(diff.max_difference), "at_x": _num(diff.at_x),
                "mc_cdf_band": _num(band),
                "first_passage_reliability": _prob(ev.first_passage[s, i_a]),
                "compare_first_passage_reliability": _prob(other.first_passage[t, i_b]),
            })  # fmt: skip
    out = {
        "path": str(other.path), "method": other.method, "points": other.n_point,
        "section_position_m": pos, "compare_section_position_m": float(other.pdf_position[o_sec]),
        "max_cdf_difference": {
            n: _num(np.nanmax([r["max_cdf_difference"] if r["max_cdf_difference"] is not None else np.nan
                               for r in rows if r["index"] == n]))
            if any(r["max_cdf_difference"] is not None for r in rows if r["index"] == n) else None
            for n in names
        },  # fmt: skip
        "results": rows,
    }
    return out, o_sec


def _csv(path: Path, header: Sequence[str], rows: Sequence[Sequence]) -> Path:
    def cell(v):
        if v is None:
            return ""
        if isinstance(v, float):
            return repr(v) if math.isfinite(v) else ""
        return v

    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow([cell(v) for v in r])
    return path


def _write_tables(tdir: Path, summary: dict) -> list[Path]:
    names = [d["name"] for d in summary["indices"]]
    res = summary["results"]
    by = {(r["index"], r["speed_kmh"]): r for r in res}
    files = []
    rows = []
    for sp in summary["speeds"]:
        for stat in ("min", "max"):
            rows.append([sp["speed_kmh"], stat] + [by[(n, sp["speed_kmh"])][f"reliability_{stat}"] for n in names])
    files.append(_csv(tdir / "table3.csv", ["speed_kmh", "statistic"] + names, rows))
    if summary.get("line"):
        keys = ["speed_kmh", "unbalanced_acceleration_m_s2", "cant_deficiency_mm"]
        files.append(_csv(tdir / "line.csv", keys, [[r[k] for k in keys] for r in summary["line"]["speeds"]]))
    sens = summary.get("sensitivity")
    if sens:
        nb = max(len(r["bins"]) for r in sens["results"]) if sens["results"] else 0
        keys = ["index", "speed_kmh", "parameter", "first_order_extreme", "first_order_exceedance"]
        head = keys + [f"bin{b}_{k}" for b in range(nb) for k in ("low", "high", "probability", "reliability", "samples")]
        files.append(_csv(tdir / "sensitivity.csv", head, [[r[k] for k in keys] + [bn[k] for bn in r["bins"] for k in
                                                            ("low", "high", "probability", "reliability", "samples")]
                                                           for r in sens["results"]]))
    if summary.get("ride_comfort"):
        keys = ["speed_kmh", "direction", "samples", "probability_finished", "mean", "median", "q997", "max", "grade"]
        files.append(_csv(tdir / "sperling.csv", keys, [[r[k] for k in keys] for r in summary["ride_comfort"]]))
    limits = {d["name"]: d["limit"] for d in summary["indices"]}
    units = {d["name"]: d["units"] for d in summary["indices"]}
    rows = [
        [r["index"], units[r["index"]], r["speed_kmh"], limits[r["index"]]["kind"], limits[r["index"]]["lower"],
         limits[r["index"]]["upper"], r["reliability_min"], r["reliability_max"], r["first_passage_reliability"],
         r["first_passage_low"], r["first_passage_high"], summary["required_reliability"], r["extreme_at_required"],
         r["extreme_limit"], r["extreme_units"], r["verdict"], r["verdict_reliability"]]
        for r in res
    ]  # fmt: skip
    files.append(_csv(tdir / "reliability.csv",
                      ["index", "units", "speed_kmh", "limit_kind", "limit_lower", "limit_upper", "reliability_min",
                       "reliability_max", "first_passage_reliability", "first_passage_low", "first_passage_high",
                       "required_reliability", "extreme_at_required", "extreme_limit", "extreme_units", "verdict",
                       "verdict_reliability"],
                      rows))  # fmt: skip
    rows = [[r["index"], r["speed_kmh"], lv["probability"], lv["value"], r["extreme_units"]]
            for r in res for lv in r["levels"]]  # fmt: skip
    files.append(_csv(tdir / "levels.csv", ["index", "speed_kmh", "probability", "extreme_value", "units"], rows))
    pairing = summary.get("pairing")
    if pairing:
        files.append(_csv(tdir / "rolling_radius_difference.csv", ["y_mm", "delta_r_mm"],
                          pairing["rolling_radius_difference_mm"]))
    cmp_ = summary["comparison"]
    if cmp_ is not None:
        rows = [[r["index"], r["speed_kmh"], cmp_["section_position_m"], r["max_cdf_difference"], r["at_x"],
                 r["mc_cdf_band"], r["first_passage_reliability"], r["compare_first_passage_reliability"]]
                for r in cmp_["results"]]  # fmt: skip
        files.append(_csv(tdir / "compare.csv",
                          ["index", "speed_kmh", "section_m", "max_cdf_difference", "at_x", "mc_cdf_band",
                           "first_passage_reliability", "compare_first_passage_reliability"], rows))  # fmt: skip
    if len(summary.get("comparisons") or []) >= 2:
        rows = [[c["path"], c["method"], c["points"], r["index"], r["speed_kmh"], c["section_position_m"],
                 r["max_cdf_difference"], r["at_x"], r["mc_cdf_band"]]
                for c in summary["comparisons"] for r in c["results"]]  # fmt: skip
        files.append(_csv(tdir / "compare_all.csv", ["file", "method", "points", "index", "speed_kmh", "section_m",
                                                     "max_cdf_difference", "at_x", "mc_cdf_band"], rows))
    return files


def _label(method: str) -> str:
    return {"pdem": "PDEM", "mc": "Monte Carlo"}.get(method, method or "?")


def _make_plots(pdir: Path, ev: Evolution, other: Evolution | None, summary: dict, names, speed_rows,
                other_rows, section: int, o_section: int | None) -> list[dict]:  # fmt: skip
    from vtsafety.report import plots

    out: list[dict] = []
    required = summary["required_reliability"]
    kmh = to_kmh(ev.speed)

    def add(kind, name, s, files, caption):
        out.append({"kind": kind, "index": name, "speed_kmh": None if s is None else float(kmh[s]),
                    "png": f"plots/{files[0].name}", "svg": f"plots/{files[1].name}",
                    "csv": f"plots/{files[2].name}", "caption": caption})  # fmt: skip

    speed_colour = {s: f"C{i % 10}" for i, s in enumerate(speed_rows)}  # one colour per speed in every figure

    for name in names:
        d = ev.indices[name]
        a = d.arrays
        lim = (d.limit_kind, d.limit_lower, d.limit_upper)
        slug = _slug(name)
        pos = float(ev.pdf_position[section])
        have = [s for s in speed_rows if np.all(np.isfinite(a["x"][s]))]  # no data: nothing to draw
        curves = [(f"{kmh[s]:g} km/h", a["x"][s], a["cdf"][s, section],
                   {"color": speed_colour[s], "band": a["cdf_band"][s] if ev.method == "mc" else None}) for s in have]
        files = plots.cdf_section(pdir / f"cdf_{slug}", title=f"{name}: CDF at s = {pos:g} m", units=d.units,
                                  curves=curves, limit=lim, name=name)  # fmt: skip
        add("cdf_section", name, None, files, f"{name}: cumulative distribution at the section s = {pos:g} m")
        for s in have:
            tag = speed_tag(kmh[s])
            files = plots.pdf_surface(pdir / f"pdf_{slug}_{tag}", title=f"{name} at {kmh[s]:g} km/h",
                                      units=d.units, positions=ev.pdf_position, x=a["x"][s], pdf=a["pdf"][s],
                                      limit=lim, name=name)  # fmt: skip
            add("pdf_surface", name, s, files, f"{name} at {kmh[s]:g} km/h: PDF p(x, s) along the mileage")
            band = (a["reliability_low"][s], a["reliability_high"][s]) if ev.method == "mc" else None
            files = plots.mileage(pdir / f"mileage_{slug}_{tag}", title=f"{name} at {kmh[s]:g} km/h",
                                  units=d.units, position=ev.position, mean=a["mean"][s], levels=ev.level,
                                  q_upper=a["quantile_upper"][s], q_lower=a["quantile_lower"][s],
                                  reliability=a["reliability"][s], band=band, required=required,
                                  limit=lim, name=name)  # fmt: skip
            add("mileage", name, s, files,
                f"{name} at {kmh[s]:g} km/h: equal-probability curves and reliability along the mileage")
        if len(speed_rows) >= 2:
            res = [r for r in summary["results"] if r["index"] == name]
            values = []
            for p in PAPER_LEVELS:
                v = np.array([next(lv["value"] for lv in r["levels"] if lv["probability"] == p) for r in res],
                             dtype=float)  # None -> nan  # fmt: skip
                values.append((f"{100 * p:.1f} %", v))
            order = np.argsort(kmh[list(speed_rows)])
            values = [(lab, v[order]) for lab, v in values]
            files = plots.speed_dependence(pdir / f"speed_{slug}", title=f"{name}: extreme value versus speed",
                                           units=d.extreme_units, speed_kmh=kmh[list(speed_rows)][order],
                                           values=values, limit_value=d.extreme_limit(), name=name)  # fmt: skip
            add("speed", name, None, files,
                f"{name}: extreme value over the window at 68.3/95.4/99.7 % probability versus speed")
            line = summary.get("line")
            if line and name in BY_NAME and BY_NAME[name].guiding:
                deficiency = np.array([r["cant_deficiency_mm"] for r in line["speeds"]])[order]
                files = plots.speed_dependence(
                    pdir / f"deficiency_{slug}", title=f"{name}: extreme value versus cant deficiency",
                    units=d.extreme_units, speed_kmh=kmh[list(speed_rows)][order], values=values,
                    limit_value=d.extreme_limit(), name=name, x=deficiency, x_label="cant deficiency [mm]")
                add("deficiency", name, None, files,
                    f"{name}: extreme value at 68.3/95.4/99.7 % probability versus the cant deficiency "
                    f"(R = {line['radius_m']:g} m, cant {line['cant_mm']:g} mm; negative: cant excess)")
        sd = ev.sensitivity
        if sd is not None and ev.point_probability is not None:
            i = ev.index_names.index(name)
            for s in speed_rows:
                panels = [(pname, sd["parameter_units"][j], sd["parameter_value"][:, j],
                           float(sd["first_order_extreme"][i, s, j]), float(sd["first_order_exceedance"][i, s, j]),
                           sd["bin_edges"][i, s, j], sd["bin_reliability"][i, s, j])
                          for j, pname in enumerate(sd["parameter"])]
                files = plots.sensitivity(pdir / f"sensitivity_{slug}_{speed_tag(kmh[s])}",
                                          title=f"{name} at {kmh[s]:g} km/h: extreme value against the uncertain parameters",
                                          units=d.extreme_units, limit_value=d.extreme_limit(),
                                          extreme=sd["point_extreme"][i, s], within=sd["point_within"][i, s].astype(bool),
                                          probability=ev.point_probability, parameters=panels)  # fmt: skip
                add("sensitivity", name, s, files,
                    f"{name} at {kmh[s]:g} km/h: each sample's extreme value W against each uncertain parameter, "
                    "with the exceedance probability of the parameter's equal-probability bins (grey steps, right axis)")
        if other is not None:
            b = other.indices[name].arrays
            cmp_rows = {r["speed_kmh"]: r for r in summary["comparison"]["results"] if r["index"] == name}
            curves = []
            for s, t in zip(speed_rows, other_rows):
                if not (np.all(np.isfinite(a["x"][s])) and np.all(np.isfinite(b["x"][t]))):
                    continue
                diff = cmp_rows[float(kmh[s])]["max_cdf_difference"]
                dtxt = "n/a" if diff is None else f"{diff:.4f}"
                # both curves of a speed in its colour: the main file solid, the compared one dashed,
                # a Monte Carlo curve with its DKW band
                curves.append((f"{_label(ev.method)} {kmh[s]:g} km/h ({_count(ev)})", a["x"][s],
                               a["cdf"][s, section], {"color": speed_colour[s],
                                                      "band": a["cdf_band"][s] if ev.method == "mc" else None}))
                curves.append((f"{_label(other.method)} {kmh[s]:g} km/h ({_count(other)}), max diff {dtxt}",
                               b["x"][t], b["cdf"][t, o_section],
                               {"color": speed_colour[s], "linestyle": "--",
                                "band": b["cdf_band"][t] if other.method == "mc" else None}))  # fmt: skip
            files = plots.cdf_section(pdir / f"compare_{slug}",
                                      title=f"{name}: {_label(ev.method)} against {_label(other.method)} at s = {pos:g} m",
                                      units=d.units, curves=curves, limit=lim, name=name)  # fmt: skip
            add("compare", name, None, files,
                f"{name}: {_label(ev.method)} and {_label(other.method)} CDFs at s = {pos:g} m")
    return out


def _count(ev: Evolution) -> str:
    """``1000 samples`` (Monte Carlo) or ``100 points`` (PDEM, representative points)."""
    return f"{ev.n_point} {'samples' if ev.method == 'mc' else 'points'}"


def _figure_12(pdir: Path, ev: Evolution, others, summary: dict, names, speed_rows, section: int) -> list[dict]:
    """The paper's Fig. 12 layout: per speed, one panel per index with the CDF at the section of
    this file (with its DKW band when it is Monte Carlo) and of every compared file."""
    from vtsafety.report import plots

    pos = float(ev.pdf_position[section])
    kmh = to_kmh(ev.speed)
    # each compared file by its name, or by folder and name where names repeat (run directories
    # all hold an evolution.h5)
    names_ = [o.path.name for o, _ in others]
    tags = [n if names_.count(n) == 1 else f"{o.path.parent.name}/{n}" for n, (o, _) in zip(names_, others)]
    out = []
    for j, s in enumerate(speed_rows):
        panels = []
        for name in names:
            a = ev.indices[name].arrays
            curves = [(f"{_label(ev.method)} ({_count(ev)})", a["x"][s], a["cdf"][s, section],
                       {"color": "black", "band": a["cdf_band"][s] if ev.method == "mc" else None})]
            for i, (o, rows) in enumerate(others):
                b = o.indices[name].arrays
                t = rows[j]
                o_sec = int(np.argmin(np.abs(o.pdf_position - pos)))
                diff = next(r["max_cdf_difference"] for r in summary["comparisons"][i]["results"]
                            if r["index"] == name and r["speed_kmh"] == float(kmh[s]))
                dtxt = "n/a" if diff is None else f"{diff:.3f}"
                curves.append((f"{_label(o.method)} ({_count(o)}, {tags[i]}), max |ΔF| {dtxt}",
                               b["x"][t], b["cdf"][t, o_sec],
                               {"color": f"C{i % 10}", "linestyle": "--",
                                "band": b["cdf_band"][t] if o.method == "mc" else None}))  # fmt: skip
            d = ev.indices[name]
            panels.append((name, d.units, curves, (d.limit_kind, d.limit_lower, d.limit_upper)))
        tag = speed_tag(kmh[s])
        files = plots.cdf_panels(pdir / f"fig12_{tag}", title=f"CDFs at s = {pos:g} m, {kmh[s]:g} km/h", panels=panels)
        out.append({"kind": "fig12", "index": "all", "speed_kmh": float(kmh[s]), "png": f"plots/{files[0].name}",
                    "svg": f"plots/{files[1].name}", "csv": f"plots/{files[2].name}",
                    "caption": f"CDF of every index at s = {pos:g} m, {kmh[s]:g} km/h: {_label(ev.method)} "
                               f"({_count(ev)}) and {len(others)} compared files (paper Fig. 12)"})
    return out


#: What a report directory holds; ``--force`` replaces only a directory of these (or an empty one).
_REPORT_ENTRIES = {"index.html", "index.md", "summary.json", "scenario.yaml", "tables", "plots"}


def _replaceable(output: Path) -> bool:
    """True for an empty directory or one that vts report wrote (its summary.json says so and it
    holds nothing else): ``--force`` never deletes a user's own files."""
    names = {p.name for p in output.iterdir()}
    if not names:
        return True
    if not names <= _REPORT_ENTRIES or "summary.json" not in names:
        return False
    try:
        return json.loads((output / "summary.json").read_text(encoding="utf-8")).get("format") == FORMAT
    except (OSError, ValueError, AttributeError):
        return False


def _refuse_foreign(output: Path) -> None:
    if output.is_dir() and not _replaceable(output):
        raise StoreError(f"{output}: exists and is not a vts report directory (it holds other files); --force "
                         "replaces only report directories, choose another output")


def _finish_directory(partial: Path, output: Path, force: bool) -> None:
    """Rename ``partial`` onto ``output``; an existing output (force, a report directory only) is
    removed only after that."""
    if output.exists():
        if not force:  # re-checked: something may have created it meanwhile
            raise StoreError(f"{output}: output exists; pass --force to replace it")
        _refuse_foreign(output)
        old = Path(tempfile.mkdtemp(prefix=f".{output.name}.old-", dir=output.parent))
        os.replace(output, old)
        try:
            os.replace(partial, output)
        except BaseException:
            os.replace(old, output)
            raise
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(partial, output)


def check_report_output(output_dir: str | os.PathLike, *, force: bool) -> Path:
    """Validate the report directory before any work: refuse an existing one without ``force``."""
    out = Path(output_dir)
    if out.exists() and not out.is_dir():
        raise StoreError(f"{out}: exists and is not a directory")
    if out.exists() and not force:
        raise StoreError(f"{out}: output exists; pass --force to replace it")
    if out.exists():
        _refuse_foreign(out)
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise StoreError(f"{out}: parent directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise StoreError(f"{out}: parent directory {parent} is not writable")
    return out


def build_report(
    evolution_path: str | os.PathLike,
    output_dir: str | os.PathLike,
    *,
    compare: str | os.PathLike | Sequence[str | os.PathLike] | None = None,
    fmt: str = "html",
    force: bool = False,
    indices: Sequence[str] | None = None,
    speeds: Sequence[float] | None = None,
    section: float | None = None,
    required_reliability: float | None = None,
    plots: bool = True,
    log: Callable[[str], None] | None = None,
) -> Path:
    """Build the report directory of an evolution file.

    Parameters
    ----------
    evolution_path : path
        ``evolution.h5`` from ``vts evolve``.
    output_dir : path
        Report directory to create (written under a unique temporary name, renamed at the end); an
        existing one is replaced with ``force`` only when it is a report directory.
    compare : path or list of paths, optional
        Evolution files of the same indices and speeds whose CDFs are put beside the main file's.
        With two or more (e.g. PDEM with 100, 500 and 1000 points against a Monte Carlo main
        file) the report adds the paper's Fig. 12 layout and a table of every file's largest CDF
        difference from the main file (``tables/compare_all.csv``).
    fmt : {"html", "md"}
        Page format: ``index.html`` (offline, no network assets) or ``index.md``.
    force : bool
        Replace an existing report directory (only once the new one is complete).
    indices : sequence of str, optional
        Indices to report (default all in the file).
    speeds : sequence of float, optional
        Speeds to report [km/h] (default all in the file).
    section : float, optional
        Mileage of the CDF section [m] (nearest stored PDF position; default mid-range).
    required_reliability : float, optional
        Probability required for a positive verdict [1]; default the scenario's
        ``evaluation.required_reliability``, else 0.997.
    plots : bool
        Draw the figures (needs matplotlib). Default True.
    log : callable, optional
        Receives one-line progress messages.

    Returns
    -------
    Path
        The report directory.

    Raises
    ------
    StoreError
        Missing/wrong-kind/incomplete input, comparison file of other indices or speeds, existing
        output without ``force``.
    ConfigError
        Unknown format, index or speed; required reliability outside (0, 1); matplotlib missing.
    """
    say = log or (lambda msg: None)
    if fmt not in FORMATS:
        raise ConfigError(f"[format] unknown report format {fmt!r}; valid: {', '.join(FORMATS)}")
    out = check_report_output(output_dir, force=force)
    if plots:
        from vtsafety.report.plots import require_matplotlib

        require_matplotlib()
    ev = read_evolution(evolution_path)
    names = select_indices(ev, indices)
    speed_rows = select_speeds(ev, speeds)
    sec = section_row(ev, section)
    other = other_rows = None
    compares = [] if compare is None else [compare] if isinstance(compare, (str, os.PathLike)) else list(compare)
    seen = {Path(evolution_path).resolve()}
    others: list[tuple[Evolution, list[int]]] = []
    for path in compares:
        if Path(path).resolve() == Path(evolution_path).resolve():
            raise StoreError(f"{path}: the comparison file is the report's own input")
        if Path(path).resolve() in seen:
            raise StoreError(f"{path}: given twice to compare")
        seen.add(Path(path).resolve())
        o = read_evolution(path)
        others.append((o, check_comparable(ev, o, names, speed_rows)))
    if others:
        other, other_rows = others[0]
    scen = scenario_info(ev.scenario_yaml)
    if scen["processing"] is not None and not str(ev.attrs.get("source_extremes", "")):
        scen["processing"] = {**scen["processing"], "extremes": (
            "from an older or foreign histories file that does not say how its extremes were taken "
            "(older vts: from the stored, band-limited samples, not at every time step)")}
    if required_reliability is not None:
        required, req_source = _check_required(required_reliability, "required_reliability"), "option"
    elif scen["required_reliability"] is not None:
        required = _check_required(scen["required_reliability"], "evaluation -> required_reliability")
        req_source = "scenario"
    else:
        required, req_source = DEFAULT_REQUIRED, "default"

    summary = _plan(ev, names, speed_rows, required, sec, req_source, scen)
    o_sec = None
    if other is not None:
        summary["comparison"], o_sec = _comparison(ev, other, names, speed_rows, other_rows, sec)
        # every compared file against this one (paper Fig. 12: several PDEM point counts against one
        # Monte Carlo reference, given as the report's own input)
        summary["comparisons"] = [_comparison(ev, o, names, speed_rows, rows, sec)[0] for o, rows in others]

    from vtsafety.io.hdf5 import exclusive

    with exclusive(out):  # one report at a time on an output
        # a unique temporary directory beside the output: two reports on one output never share or
        # delete each other's partial work, and nothing of the user's is removed
        partial = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent if str(out.parent) else "."))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(partial, 0o777 & ~umask)  # mkdtemp makes it private; a report is as readable as any output
        try:
            (partial / "tables").mkdir(parents=True)
            (partial / "plots").mkdir()
            (partial / "scenario.yaml").write_text(ev.scenario_yaml, encoding="utf-8")
            tables = _write_tables(partial / "tables", summary)
            figures: list[dict] = []
            if plots:
                say(f"report: drawing figures for {len(names)} index(es) at {len(speed_rows)} speed(s)")
                figures = _make_plots(partial / "plots", ev, other, summary, names, speed_rows, other_rows, sec, o_sec)
                if len(others) >= 2:
                    figures += _figure_12(partial / "plots", ev, others, summary, names, speed_rows, sec)
            page = "index.html" if fmt == "html" else "index.md"
            summary["files"] = {
                "index": page, "scenario": "scenario.yaml",
                "tables": [f"tables/{p.name}" for p in tables], "plots": figures,
            }  # fmt: skip
            from vtsafety.report.render import render_html, render_markdown

            text = (render_html if fmt == "html" else render_markdown)(summary, ev.scenario_yaml)
            (partial / page).write_text(text, encoding="utf-8")
            (partial / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")
            _finish_directory(partial, out, force)
        except BaseException:
            shutil.rmtree(partial, ignore_errors=True)
            raise
    say(f"report: written to {out}")
    return out


def load_summary(report_dir: str | os.PathLike) -> dict:
    """The ``summary.json`` of a report directory."""
    return json.loads((Path(report_dir) / "summary.json").read_text(encoding="utf-8"))


__all__ = ["FORMAT", "FORMAT_VERSION", "PAPER_LEVELS", "build_report", "check_report_output",
           "load_summary", "scenario_info", "speed_tag"]  # fmt: skip
