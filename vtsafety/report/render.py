"""The report page, HTML (offline: inline style, relative image links) or Markdown, from the summary.

Everything on the page is taken from the summary dict that is also written as ``summary.json``,
so the page and the machine-readable file cannot disagree.
"""

from __future__ import annotations

import html
from typing import Callable

#: Section ids / headings, in page order (``docs/report-format.md``).
SECTIONS = (
    ("verdicts", "Verdicts"),
    ("summary", "Scenario summary"),
    ("line", "Line: curve and cant deficiency"),
    ("provenance", "Provenance"),
    ("table3", "Probability of staying within the limits (Table 3)"),
    ("first-passage", "First-passage reliability"),
    ("levels", "Index at probability levels"),
    ("ride", "Ride comfort (Sperling index)"),
    ("sensitivity", "Sensitivity to the uncertain parameters"),
    ("comparison", "Comparison"),
    ("figures", "Figures"),
    ("files", "Tables and data"),
    ("scenario", "Scenario"),
)

RIDE_TEXT = ("Sperling ride index W_z of each sample (maximum over 5 s segments at the reference floor point; "
             "a comfort measure, not part of the safety verdict): probability-weighted statistics over the finished "
             "samples, graded per GB/T 5599 (excellent < 2.5, good < 2.75, acceptable < 3.0) by the maximum.")

_CSS = """
body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0}th,td{border:1px solid #bbb;padding:2px 8px;text-align:right}
th{background:#eee}td.l,th.l{text-align:left}.pass{color:#176117;font-weight:bold}
table.matrix td{font-family:monospace}ul.toc{columns:2;font-size:0.95em}
table{display:block;max-width:100%;overflow-x:auto}
.fail{color:#a00;font-weight:bold}.other{color:#666;font-weight:bold}figure{margin:1em 0}
img{max-width:100%}pre{background:#f6f6f6;padding:0.5em;overflow:auto}
"""


def _hidden(sid: str, summary: dict) -> bool:
    """Sections without content for this summary (no comparison, tangent track)."""
    return ((sid == "comparison" and summary.get("comparison") is None) or (sid == "line" and not summary.get("line"))
            or (sid == "sensitivity" and not summary.get("sensitivity")))


def line_text(line: dict) -> str:
    """The line in one sentence."""
    parts = []
    for s in line["segments"]:
        if s["type"] == "curve":
            parts.append(f"{s['direction']} curve R = {s['radius_m']:g} m, cant {s['cant_mm']:g} mm, {s['length_m']:g} m")
        else:
            parts.append(f"{s['type']} {s['length_m']:g} m")
    return (f"From {line['start_m']:g} m: " + "; ".join(parts) + ". Unbalanced lateral acceleration "
            f"V²/R cos φ − g sin φ and cant deficiency at the car body with the leading wheelset at the middle of "
            f"the evaluation window ({line['reference_position_m']:g} m); positive: deficiency, negative: excess.")


def _f(v, digits: int = 4, fmt: str = "f") -> str:
    if v is None:
        return "n/a"
    return f"{v:.{digits}{fmt}}"


def _g(v) -> str:
    return "n/a" if v is None else f"{v:.6g}"


def page_units(text: str) -> str:
    """Units in the page's text: ``m/s^2`` -> ``m/s²`` (the terminal lines and the files keep ASCII)."""
    return text.replace("^-1", "⁻¹").replace("^2", "²").replace("^3", "³")


def verdict_line(r: dict, summary: dict, limit_text: str) -> str:
    """One line: ``PASS  derailment_left at 350 km/h: first-passage reliability ... >= ...``."""
    req = summary["required_reliability"]
    head = f"{r['verdict'].upper().replace('_', ' ')}  {r['index']} at {r['speed_kmh']:g} km/h"
    if r["verdict"] in ("pass", "fail"):
        rel = "≥" if r["verdict"] == "pass" else "<"
        if r["reason"]:  # decided on the lowest instantaneous reliability (analysis.decisive_reliability)
            return f"{head}: reliability {_f(r['verdict_reliability'], 6)} {rel} required {req:g}, {r['reason']}"
        unit = "" if r["extreme_units"] in ("", "1") else f" {r['extreme_units']}"
        return (f"{head}: first-passage reliability {_f(r['first_passage_reliability'], 6)} {rel} required "
                f"{req:g} (limit {limit_text}; extreme value at {100 * req:g} %: {_g(r['extreme_at_required'])}{unit}, "
                f"its limit {_g(r['extreme_limit'])})")  # fmt: skip
    return f"{head}: {r['reason']}"


SENSITIVITY_TEXT = (
    "Vehicle, track and contact parameters were random variables of the study beside the irregularity. S(W): "
    "first-order (variance-based) index of the extreme value W over the evaluation window, the share of its "
    "variance that the parameter alone explains; S(exceed): the same of the exceedance indicator, samples that "
    "did not finish counting as exceedance (n/a when nothing exceeds). Both are estimated from the study's own "
    "samples by equal-probability binning (Plischke, Borgonovo and Smith 2013). A parameter of no influence "
    "still gets an S of about the noise floor stated below (independent random points; a Sobol set is less "
    "noisy), and only an S above the noise threshold (floor plus two standard deviations) separates a parameter "
    "from none: more points lower both. The decisive parameter of each index is the one with the largest S; "
    "its bins give the reliability an engineer reads off: P(W within the limit | parameter in the bin). "
    "The verdicts above average over the parameters' distributions; they are not the worst case of any "
    "parameter (a load case such as the empty car is a fixed state: read its bin, or run it fixed).")


def noise_text(sens: dict) -> str:
    return (f"Noise floor of S with these samples: {sens['noise_floor']:.3f}; noise threshold: "
            f"{sens['noise_threshold']:.3f}.")


def _bin_text(bins: list[dict]) -> str:
    return "; ".join(f"{_g(b['low'])}..{_g(b['high'])}: {_f(b['reliability'], 4)}" for b in bins)


def _tables(summary: dict) -> dict[str, tuple[list[str], list[list[str]]]]:
    """Header and rows of every table of the page (cells as text)."""
    names = [d["name"] for d in summary["indices"]]
    res = {(r["index"], r["speed_kmh"]): r for r in summary["results"]}
    out: dict[str, tuple[list[str], list[list[str]]]] = {}
    rows = []
    for sp in summary["speeds"]:
        v = sp["speed_kmh"]
        for stat in ("min", "max"):
            rows.append([f"{v:g} km/h", stat.capitalize()] + [_f(res[(n, v)][f"reliability_{stat}"]) for n in names])
    out["table3"] = (["speed", ""] + names, rows)
    line = summary.get("line")
    out["line"] = (["speed", "", "unbalanced lateral acceleration [m/s²]", "cant deficiency [mm]"],
                   [[f"{r['speed_kmh']:g} km/h", "", _f(r["unbalanced_acceleration_m_s2"], 3),
                     _f(r["cant_deficiency_mm"], 1)] for r in (line["speeds"] if line else [])])
    speeds = [sp["speed_kmh"] for sp in summary["speeds"]]
    rows = []
    for n in names:
        cells = []
        for v in speeds:
            r = res.get((n, v))
            cells.append("n/a" if r is None else
                         f"{r['verdict'].upper().replace('_', ' ')} {_f(r['verdict_reliability'], 6)}"
                         + (" *" if r["verdict_reliability"] != r["first_passage_reliability"] else ""))
        rows.append([n, ""] + cells)
    out["matrix"] = (["index", ""] + [f"{v:g} km/h" for v in speeds], rows)
    lim = {d["name"]: d["limit"]["text"] for d in summary["indices"]}
    rows = []
    for r in summary["results"]:
        band = ""
        if r["first_passage_low"] is not None:
            band = f"[{_f(r['first_passage_low'])}, {_f(r['first_passage_high'])}]"
        rows.append([r["index"], f"{r['speed_kmh']:g} km/h", page_units(lim[r["index"]]),
                     _f(r["first_passage_reliability"], 6), band, _g(r["extreme_at_required"]),
                     _g(r["extreme_limit"]), r["verdict"]])  # fmt: skip
    req = summary["required_reliability"]
    out["first-passage"] = (
        ["index", "speed", "limit", "first-passage reliability", "confidence band", f"W at {100 * req:g} %",
         "limit on W", "verdict"], rows)  # fmt: skip
    probs = [lv["probability"] for lv in summary["results"][0]["levels"]] if summary["results"] else []
    rows = [[r["index"], f"{r['speed_kmh']:g} km/h", page_units(r["extreme_units"])]
            + [_g(lv["value"]) for lv in r["levels"]] for r in summary["results"]]  # fmt: skip
    out["levels"] = (["index", "speed", "unit"] + [f"{100 * p:g} %" for p in probs], rows)
    rows = [[f"{r['speed_kmh']:g} km/h", r["direction"], str(r["samples"]), _g(r["mean"]), _g(r["median"]),
             _g(r["q997"]), _g(r["max"]), r["grade"]] for r in summary.get("ride_comfort") or []]
    out["ride"] = (["speed", "direction", "samples", "mean", "median", "99.7 %", "max", "grade (of max)"], rows)
    sens = summary.get("sensitivity")
    if sens:
        def dist(p):
            d = p["distribution"]
            if d is None:
                return "derived" if p["name"] == "equivalent_conicity" else "n/a"
            if d["kind"] == "uniform":
                return f"uniform {_g(d['low'])}..{_g(d['high'])}"
            text = f"{d['kind']} mean {_g(d['mean'])}, std {_g(d['std'])}"
            return text + (f", {_g(d['low'])}..{_g(d['high'])}" if d["kind"] == "truncated_normal" else "")
        out["sensitivity-parameters"] = (
            ["parameter", "unit", "distribution", "sample range", "source"],
            [[p["name"], p["units"] or "-", dist(p), f"{_g(p['sample_min'])} .. {_g(p['sample_max'])}", p["source"]]
             for p in sens["parameters"]])  # fmt: skip
        pnames = [p["name"] for p in sens["parameters"]]
        by = {(r["index"], r["speed_kmh"], r["parameter"]): r for r in sens["results"]}
        rows = []
        for dcs in sens["decisive"]:
            cells = []
            for pn in pnames:
                r = by[(dcs["index"], dcs["speed_kmh"], pn)]
                cells.append(f"{_f(r['first_order_extreme'], 2)} ({_f(r['first_order_exceedance'], 2)})")
            rows.append([dcs["index"], f"{dcs['speed_kmh']:g} km/h"] + cells)
        out["sensitivity"] = (["index", "speed"] + [f"S(W) (S(exceed)): {pn}" for pn in pnames], rows)
        out["sensitivity-decisive"] = (
            ["index", "speed", "decisive parameter", "by", "S", "above the noise", "P(within | bin), bins low..high"],
            [[d_["index"], f"{d_['speed_kmh']:g} km/h", d_["parameter"], d_["by"], _f(d_["first_order"], 2),
              "yes" if d_["separable"] else "no", _bin_text(d_["bins"])] for d_ in sens["decisive"]])  # fmt: skip
    c = summary.get("comparison")
    if c is not None:
        rows = [[r["index"], f"{r['speed_kmh']:g} km/h", _f(r["max_cdf_difference"]), _g(r["at_x"]),
                 _f(r["mc_cdf_band"]), _f(r["first_passage_reliability"], 6),
                 _f(r["compare_first_passage_reliability"], 6)] for r in c["results"]]  # fmt: skip
        many = summary.get("comparisons") or []
        if len(many) >= 2:
            by = [{(r["index"], r["speed_kmh"]): r for r in cm["results"]} for cm in many]
            rows_all = []
            for r in c["results"]:
                key = (r["index"], r["speed_kmh"])
                rows_all.append([r["index"], f"{r['speed_kmh']:g} km/h"]
                                + [_f(b[key]["max_cdf_difference"]) for b in by] + [_f(r["mc_cdf_band"])])
            out["comparison-all"] = (["index", "speed"] + [f"{cm['method']} {cm['points']} points" for cm in many]
                                     + ["MC DKW band"], rows_all)  # fmt: skip
        out["comparison"] = (["index", "speed", "max |ΔF|", "at x", "MC DKW band", "first passage (this)",
                              "first passage (compared)"], rows)  # fmt: skip
    return out


def _summary_items(summary: dict) -> list[tuple[str, str]]:
    sc, src = summary["scenario"], summary["source"]
    items = [
        ("scenario", sc["name"] or "(unnamed)"),
        ("description", sc["description"] or ""),
        ("evolution file", src["path"]),
        ("method", {"pdem": "PDEM (GDEE)", "mc": "Monte Carlo"}.get(src["method"], src["method"])),
        ("representative points", str(src["points"])),
        ("required reliability", f"{summary['required_reliability']:g} (from {summary['required_reliability_source']})"),
        ("verdict basis", "first-passage reliability over the evaluation window >= required"),
        ("CDF section", f"s = {summary['section_position_m']:g} m"),
    ]
    proc = summary.get("processing")
    if proc:
        items += [("limit set", proc["limit_set"]), ("track model", proc["track"]),
                  ("signal evaluation", proc["evaluation"]),
                  ("extremes", proc["extremes"]), ("stored histories", proc["storage"]),
                  ("instantaneous results", proc["instantaneous"])]
    pair = summary.get("pairing")
    if pair:
        lam = pair["equivalent_conicity_3mm"]
        items.append(("wheel-rail pairing",
                      f"{pair['wheel']} on {pair['rail']} (cant {pair['rail_cant']:.4g}), gauge {pair['track_gauge_mm']:g} mm, "
                      f"back-to-back {pair['back_to_back_mm']:g} mm, "
                      + ("every separate contact point" if pair.get("contact_points") == "multi" else "one contact point")
                      + " per wheel; equivalent conicity (UIC 519, 3 mm) "
                      + ("n/a" if lam is None else f"{lam:.3f}") + "; rolling-radius difference in "
                      "tables/rolling_radius_difference.csv"))
    for sp in summary["speeds"]:
        lost = "n/a" if sp["probability_lost"] is None else f"{sp['probability_lost']:.4g}"
        text = f"{sp['points_used']} of {sp['points_total']} points finished"
        if sp.get("failed_samples"):
            how = ("counted as exceedance of every index" if sp.get("failures_counted_as_exceedance")
                   else "RENORMALISED AWAY by an older vts: verdicts unavailable")
            why = "; ".join(f"{r['count']} x {r['reason']}" for r in sp.get("failure_reasons", []))
            text += f"; {sp['failed_samples']} did not finish, probability {lost} {how}" + (f" ({why})" if why else "")
        items.append((f"speed {sp['speed_kmh']:g} km/h", text))
    for d in summary["indices"]:
        unit = "" if d["units"] in ("", "1") else f" [{d['units']}]"
        items.append((f"index {d['name']}",
                      page_units(f"{d['description']}{unit}; limit {d['limit']['text']}".lstrip("; "))))
    return items


def conicity_text(summary: dict) -> str:
    """The equivalent conicity range the samples cover, in one sentence ('' without one)."""
    con = (summary.get("sensitivity") or {}).get("equivalent_conicity_range")
    if not con or con[0] is None:
        return ""
    return (f"The samples' wheel-rail pairs cover an equivalent conicity (UIC 519, 3 mm amplitude) of "
            f"{con[0]:.4f} to {con[1]:.4f}.")


def e_conicity(summary: dict) -> str:
    text = conicity_text(summary)
    return f"<p>{html.escape(text)}</p>" if text else ""


def render_html(summary: dict, scenario_yaml: str) -> str:
    """The HTML page (self-contained apart from the relative ``plots/`` and ``tables/`` links)."""
    e = html.escape
    name = summary["scenario"]["name"] or "(unnamed scenario)"
    tables = _tables(summary)
    lim = {d["name"]: d["limit"]["text"] for d in summary["indices"]}
    p: list[str] = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>Running-safety report: {e(name)}</title>", f"<style>{_CSS}</style></head><body>",
        f"<h1>Running-safety report: {e(name)}</h1>",
    ]  # fmt: skip
    ov = summary["overall"]
    cls = ov["verdict"] if ov["verdict"] in ("pass", "fail") else "other"
    p.append(f'<p>Overall: <span class="{cls}">{e(ov["verdict"].upper())}</span> at required reliability '
             f'{summary["required_reliability"]:g}' + (f' &mdash; failing: {e(", ".join(ov["failed"]))}' if ov["failed"] else "")
             + "</p>")  # fmt: skip

    def table(key: str) -> str:
        head, rows = tables[key]
        # an index name may break after its underscores, so that a table with a column per index
        # (Table 3) fits a 1280 px window (scripts/report_layout.py)
        h = "".join(f'<th class="l">{e(c)}</th>' if i < 2 else f"<th>{e(c).replace('_', '_<wbr>')}</th>"
                    for i, c in enumerate(head))
        body = "".join(
            "<tr>" + "".join(f'<td class="l">{e(c).replace(" km/h", "&nbsp;km/h")}</td>' if i < 2 else f"<td>{e(c)}</td>"
                             for i, c in enumerate(r)) + "</tr>"
            for r in rows
        )  # fmt: skip
        return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"

    # the verdict matrix (index x speed: verdict and first-passage reliability), then the contents
    head, rows = tables["matrix"]
    cells = "".join(f"<th>{e(c)}</th>" for c in head[2:])
    body = "".join(
        f'<tr><th class="l">{e(r[0])}</th>' + "".join(
            f'<td class="{c.split(" ")[0].lower() if c.split(" ")[0] in ("PASS", "FAIL") else "other"}">{e(c)}</td>'
            for c in r[2:]) + "</tr>"
        for r in rows)  # fmt: skip
    p.append(f'<table class="matrix"><thead><tr><th class="l">index</th>{cells}</tr></thead><tbody>{body}</tbody></table>')
    p.append('<nav><ul class="toc">' + "".join(
        f'<li><a href="#{sid}">{e(title)}</a></li>' for sid, title in SECTIONS
        if not _hidden(sid, summary)) + "</ul></nav>")  # fmt: skip

    for sid, title in SECTIONS:
        if _hidden(sid, summary):
            continue
        p.append(f'<section id="{sid}"><h2>{e(title)}</h2>')
        if sid == "verdicts":
            p.append("<ul>")
            for r in summary["results"]:
                c = r["verdict"] if r["verdict"] in ("pass", "fail") else "other"
                line = page_units(verdict_line(r, summary, lim[r["index"]]))
                word, rest = line.split("  ", 1)
                p.append(f'<li class="verdict"><span class="{c}">{e(word)}</span> {e(rest)}</li>')
            p.append("</ul>")
        elif sid == "summary":
            p.append("<table>" + "".join(f'<tr><th class="l">{e(k)}</th><td class="l">{e(v)}</td></tr>'
                                         for k, v in _summary_items(summary)) + "</table>")  # fmt: skip
        elif sid == "line":
            p.append(f"<p>{e(line_text(summary['line']))}</p>" + table("line"))
        elif sid == "provenance":
            p.append("<table>" + "".join(f'<tr><th class="l">{e(str(k))}</th><td class="l">{e(str(v))}</td></tr>'
                                         for k, v in summary["provenance"].items()) + "</table>")  # fmt: skip
        elif sid == "table3":
            p.append("<p>Minimum and maximum over the mileage of the instantaneous probability that each "
                     "index stays within its limit.</p>" + table("table3"))  # fmt: skip
        elif sid == "first-passage":
            p.append("<p>Probability that the index stays within its limit over the whole evaluation "
                     "window (equivalent extreme-value distribution of W).</p>" + table("first-passage"))  # fmt: skip
        elif sid == "levels":
            p.append("<p>Extreme value W over the evaluation window that is kept to with the given "
                     "probability.</p>" + table("levels"))  # fmt: skip
        elif sid == "ride":
            p.append("<p>" + e(RIDE_TEXT) + "</p>" + (table("ride") if tables["ride"][1] else
                                                      "<p>Not available: the histories hold no Sperling index.</p>"))
        elif sid == "sensitivity":
            p.append("<p>" + e(SENSITIVITY_TEXT) + "</p><p>" + e(noise_text(summary["sensitivity"])) + "</p>"
                     + e_conicity(summary) + table("sensitivity-parameters")
                     + table("sensitivity") + table("sensitivity-decisive"))
        elif sid == "comparison":
            c = summary["comparison"]
            p.append(f"<p>Compared with <code>{e(c['path'])}</code> ({e(c['method'])}, {c['points']} points) at "
                     f"s = {c['section_position_m']:g} m: largest difference of the cumulative distributions.</p>"
                     + table("comparison"))  # fmt: skip
            if "comparison-all" in tables:
                p.append("<p>Largest CDF difference of every compared file from this report's input at the "
                         "section (paper Fig. 12).</p>" + table("comparison-all"))
        elif sid == "figures":
            figs = summary["files"].get("plots", [])
            if not figs:
                p.append("<p>No figures (built without plots).</p>")
            # one collapsible group per index (the first open), so that the page stays short
            groups: dict[str, list[dict]] = {}
            for fg in figs:
                groups.setdefault(fg["index"], []).append(fg)
            for g, (index, members) in enumerate(groups.items()):
                head = "all indices" if index == "all" else index
                p.append(f'<details{" open" if g == 0 else ""}><summary>{e(head)} ({len(members)} figures)</summary>')
                for fg in members:
                    data = f', <a href="{e(fg["csv"])}">data (CSV)</a>' if fg.get("csv") else ""
                    p.append(f'<figure><img src="{e(fg["png"])}" alt="{e(fg["caption"])}" loading="lazy">'
                             f'<figcaption>{e(fg["caption"])} (<a href="{e(fg["svg"])}">SVG</a>{data})</figcaption>'
                             "</figure>")  # fmt: skip
                p.append("</details>")
        elif sid == "files":
            links = ["summary.json", summary["files"].get("scenario", "scenario.yaml")] + summary["files"].get("tables", [])
            p.append("<ul>" + "".join(f'<li><a href="{e(x)}">{e(x)}</a></li>' for x in links) + "</ul>")
        elif sid == "scenario":
            p.append(f"<details><summary>scenario YAML</summary><pre>{e(scenario_yaml)}</pre></details>")
        p.append("</section>")
    p.append("</body></html>")
    return "\n".join(p) + "\n"


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def render_markdown(summary: dict, scenario_yaml: str) -> str:
    """The Markdown page (same sections as the HTML one)."""
    name = summary["scenario"]["name"] or "(unnamed scenario)"
    tables = _tables(summary)
    lim = {d["name"]: d["limit"]["text"] for d in summary["indices"]}

    def table(key: str) -> list[str]:
        head, rows = tables[key]
        out = ["| " + " | ".join(_md_cell(c) for c in head) + " |",
               "|" + "|".join(":---" if i < 2 else "---:" for i in range(len(head))) + "|"]  # fmt: skip
        out += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in rows]
        return out + [""]

    ov = summary["overall"]
    p = [f"# Running-safety report: {name}", "",
         f"Overall: **{ov['verdict'].upper()}** at required reliability {summary['required_reliability']:g}"
         + (f" — failing: {', '.join(ov['failed'])}" if ov["failed"] else ""), ""]  # fmt: skip
    lines: dict[str, Callable[[], list[str]]] = {
        "verdicts": lambda: [f"- {page_units(verdict_line(r, summary, lim[r['index']]))}" for r in summary["results"]]
        + [""],
        "summary": lambda: ["| item | value |", "|:---|:---|"]
        + [f"| {_md_cell(k)} | {_md_cell(v)} |" for k, v in _summary_items(summary)] + [""],
        "line": lambda: [line_text(summary["line"]), ""] + table("line"),
        "provenance": lambda: ["| key | value |", "|:---|:---|"]
        + [f"| {_md_cell(k)} | {_md_cell(v)} |" for k, v in summary["provenance"].items()] + [""],
        "table3": lambda: ["Minimum and maximum over the mileage of the instantaneous probability that each "
                           "index stays within its limit.", ""] + table("table3"),
        "first-passage": lambda: ["Probability that the index stays within its limit over the whole evaluation "
                                  "window (equivalent extreme-value distribution of W).", ""] + table("first-passage"),
        "levels": lambda: ["Extreme value W over the evaluation window that is kept to with the given "
                           "probability.", ""] + table("levels"),
        "ride": lambda: [RIDE_TEXT, ""] + (table("ride") if tables["ride"][1] else
                                           ["Not available: the histories hold no Sperling index.", ""]),
        "sensitivity": lambda: [SENSITIVITY_TEXT, "", noise_text(summary["sensitivity"]), ""]
        + ([conicity_text(summary), ""] if conicity_text(summary) else [])
        + table("sensitivity-parameters") + table("sensitivity") + table("sensitivity-decisive"),
        "comparison": lambda: [f"Compared with `{summary['comparison']['path']}` ({summary['comparison']['method']}, "
                               f"{summary['comparison']['points']} points) at s = "
                               f"{summary['comparison']['section_position_m']:g} m.", ""] + table("comparison")
        + (["Largest CDF difference of every compared file from this report's input at the section "
            "(paper Fig. 12).", ""] + table("comparison-all") if "comparison-all" in tables else []),
        "figures": lambda: [x for fg in summary["files"].get("plots", [])
                            for x in (f"![{fg['caption']}]({fg['png']})", "",
                                      f"*{fg['caption']}* ([SVG]({fg['svg']})"
                                      + (f", [data (CSV)]({fg['csv']})" if fg.get("csv") else "") + ")", "")]
        or ["No figures (built without plots).", ""],
        "files": lambda: [f"- [{x}]({x})" for x in ["summary.json", summary["files"].get("scenario", "scenario.yaml")]
                          + summary["files"].get("tables", [])] + [""],
        "scenario": lambda: ["```yaml", scenario_yaml.rstrip("\n"), "```", ""],
    }  # fmt: skip
    p += table("matrix")
    shown = [(sid, title) for sid, title in SECTIONS if not _hidden(sid, summary)]
    p += ["Contents: " + " · ".join(f"[{title}](#{sid})" for sid, title in shown), ""]
    for sid, title in shown:
        p += [f'<a id="{sid}"></a>', "", f"## {title}", ""] + lines[sid]()
    return "\n".join(p)


__all__ = ["SECTIONS", "render_html", "render_markdown", "verdict_line"]
