"""Convergence of the track discretisation: safety-index extremes and rms against a refined reference.

    python scripts/study_track_convergence.py                    # the default study (about 10 min)
    python scripts/study_track_convergence.py --seeds 7 --quick  # one sample, fewer variants
    python scripts/study_track_convergence.py --json --markdown table.md
    python scripts/study_track_convergence.py --paper-cost   # one paper-study sample, new vs old default

For a few deterministic samples (the quickstart vehicle and slab track, a TB/T 3352 random-phase
realisation 2-60 m per seed, 200 m at 350 km/h after a 50 m lead-in, paper limit set: raw
signals) each variant of the track
discretisation is run once and compared with a reference that is refined in every parameter at
once: two rail modes per fastener support, a 400 m moving segment shifted every 5 m, and
dt = 4e-5 s.  Each variant changes one parameter of the candidate default (rail modes per
support, segment length, transfer step, time step as a fraction of the stability limit; the
others use the solver's 'auto' step).  Per safety index it reports the extreme over
the evaluation window (taken at the solver rate: max for load reduction and derailment
coefficient, max |x| for the others) and the rms of the fluctuation (standard deviation of the
stored history, 0.1 m spacing), as the largest relative difference to the reference over the
samples, together with the stability limit of the explicit rail integration of the variant, its
cost per step and whether it is within the 1 % target.

Prints one table row per variant (and with ``--json`` one JSON line each).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
import yaml

INDICES = ("load_reduction_left", "load_reduction_right", "derailment_left", "derailment_right",
           "wheelset_lateral_force", "carbody_acc_vertical", "carbody_acc_lateral")
SHORT = ("dP/P L", "dP/P R", "Q/P L", "Q/P R", "H", "a_z", "a_y")
UPPER = {"load_reduction_left", "load_reduction_right", "derailment_left", "derailment_right"}

BASE = """
name: track-convergence
irregularity: {spectrum: tbt3352, wavelength_min: 2 m, wavelength_max: 60 m, frequencies: 1024, spacing: 0.25 m}
sampling: {seed: SEED}
operation: {speeds: [350 km/h]}
solver: {time_step: 1.0e-4 s, lead_in: 50 m, evaluation_length: 200 m, output_spacing: 0.1 m}
track: {rail_modes: converged, window_length: 160 m, window_step: 10 m}
evaluation: {limit_set: paper}
"""

REFERENCE = {"modes_per_support": 2.0, "window_length": 400.0, "window_step": 5.0, "dt": 4e-5}


def _variants(candidate: float, quick: bool) -> list[tuple[str, dict]]:
    """(name, settings) of the variants; ``dt`` None = the solver's 'auto' step for the variant."""
    c = {"modes_per_support": candidate, "window_length": 160.0, "window_step": 10.0, "dt": None}
    out = [("reference", dict(REFERENCE)), (f"default ({candidate:g}/support, dt auto)", dict(c))]
    ratios = (0.5, 1.0, 1.5) if quick else (0.5, 1.0, 1.25, 1.5, 1.75, 2.0)
    for r in ratios:
        if r != candidate:
            out.append((f"modes {r:g}/support" + (" (paper)" if r == 0.5 else ""), {**c, "modes_per_support": r}))
    # the previous default: the paper's modes on a 250 m segment at 1e-4 s
    out.append(("paper modes, 250 m, 1e-4 s (old default)",
                {"modes_per_support": 0.5, "window_length": 250.0, "window_step": 10.0, "dt": 1e-4}))
    for w in ((100.0, 400.0) if quick else (100.0, 250.0, 400.0)):
        out.append((f"segment {w:g} m", {**c, "window_length": w}))
    for st in ((5.0, 20.0) if not quick else (20.0,)):
        out.append((f"transfer step {st:g} m", {**c, "window_step": st}))
    for f in ((0.5,) if quick else (0.7, 0.5, 0.3)):
        out.append((f"dt {f:g} x stable", {**c, "dt_fraction": f}))
    return out


def run_variant(seed: int, v: dict) -> dict:
    from vtsafety import dynamics
    from vtsafety.config import scenario_from_text
    from vtsafety.samples import create_deterministic_set
    from vtsafety.dynamics.layout import track_run_length
    from vtsafety.study import irregularity_grid, track_params
    from vtsafety.track import build_track, stable_time_step

    from vtsafety import study

    data = yaml.safe_load(BASE.replace("SEED", str(seed)))
    data["solver"]["time_step"] = "auto" if v.get("dt") is None else v["dt"]
    data["track"].update(window_length=v["window_length"], window_step=v["window_step"])
    scenario = scenario_from_text(yaml.safe_dump(data))
    tp = track_params(scenario)._replace(rail_modes_per_support=v["modes_per_support"])
    sol = scenario.solver
    tm = build_track(tp._replace(run_length=track_run_length(sol.lead_in, sol.evaluation_length),
                                 vehicle_length=study.vehicle_length(scenario)))
    solver = study.solver_params(scenario)
    if "dt_fraction" in v:
        solver = solver._replace(dt=v["dt_fraction"] * stable_time_step(tm))
    model = dynamics.build_model(study.vehicle_params(scenario), track=tp, contact=study.contact_model(scenario),
                                 solver=solver, evaluation=study.evaluation_params(scenario))
    x = irregularity_grid(scenario)
    rail = create_deterministic_set(scenario).rail_irregularity(0, x)
    speed = float(scenario.operation.speeds[0])
    t0 = time.perf_counter()
    res = dynamics.run_sample(model, x=x, rail_irregularity=rail, speed=speed)
    wall = time.perf_counter() - t0
    if res.status != dynamics.RUN_OK:
        raise RuntimeError(f"seed {seed} {v}: {res.reason}")
    ch = list(model.channels)
    ext, rms = [], []
    for n in INDICES:
        i = ch.index(n)
        ext.append(res.extreme_max[i] if n in UPPER else max(res.extreme_max[i], -res.extreme_min[i]))
        rms.append(float(np.std(res.histories[i])))
    dt = model.solver.dt
    n_steps = scenario.run_length() / (speed * dt)
    return {"extreme": np.array(ext), "rms": np.array(rms), "modes": int(tm.n_modes), "dt": dt,
            "dt_crit": float(stable_time_step(tm)), "us_per_step": 1e6 * wall / n_steps,
            "us_per_1e-4_s": 1e6 * wall / n_steps * 1e-4 / dt, "wall_s": wall}


def paper_sample_cost(repeat: int = 2) -> list[dict]:
    """Wall time of one sample of configs/paper-350kmh.yaml (100 m + 1000 m at 350 km/h, one
    core) with its converged default and with the previous default (paper modes, 250 m, 1e-4 s)."""
    from pathlib import Path

    from vtsafety import dynamics, study
    from vtsafety.config import load_scenario, scenario_from_text, scenario_to_yaml
    from vtsafety.samples import create_deterministic_set

    base = load_scenario(Path(__file__).resolve().parents[1] / "configs" / "paper-350kmh.yaml")
    out = []
    for label, extra in (("converged default", {}),
                         ("paper modes, 250 m, 1e-4 s", {"track": {"rail_modes": "paper", "window_length": 250.0},
                                                        "solver": {"time_step": 1e-4}})):
        data = yaml.safe_load(scenario_to_yaml(base))
        for sec, values in extra.items():
            data[sec].update(values)
        scenario = scenario_from_text(yaml.safe_dump(data))
        model = study.build_model(scenario)
        x = study.irregularity_grid(scenario)
        rail = create_deterministic_set(scenario).rail_irregularity(0, x)
        speed = float(scenario.operation.speeds[0])
        dynamics.run_sample(model, x=x, rail_irregularity=rail, speed=speed)  # compile / load the cache
        walls = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            res = dynamics.run_sample(model, x=x, rail_irregularity=rail, speed=speed)
            walls.append(time.perf_counter() - t0)
        sim = scenario.run_length() / speed
        wall = min(walls)
        out.append({"variant": label, "status": int(res.status), "modes": int(model.track_model.n_modes),
                    "dt": float(model.solver.dt), "wall_s": wall, "simulated_s": sim, "real_time_factor": sim / wall,
                    "us_per_step": 1e6 * wall / (sim / model.solver.dt)})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="7,11,23", help="comma list of sample seeds")
    ap.add_argument("--candidate", type=float, default=None,
                    help="modes per support of the candidate default (default: the package's converged value)")
    ap.add_argument("--quick", action="store_true", help="fewer variants")
    ap.add_argument("--json", action="store_true", help="one JSON line per variant")
    ap.add_argument("--markdown", default=None, help="also write the table to this Markdown file")
    ap.add_argument("--paper-cost", action="store_true",
                    help="only time one sample of configs/paper-350kmh.yaml, converged vs previous default")
    args = ap.parse_args(argv)
    if args.paper_cost:
        for row in paper_sample_cost():
            print(json.dumps(row) if args.json else
                  f"{row['variant']:28s} {row['modes']:5d} modes  dt {row['dt']:.3g} s  {row['wall_s']:.2f} s wall  "
                  f"RTF {row['real_time_factor']:.2f}  {row['us_per_step']:.1f} us/step")
        return 0
    from vtsafety.track import CONVERGED_MODES_PER_SUPPORT

    candidate = CONVERGED_MODES_PER_SUPPORT if args.candidate is None else args.candidate
    seeds = [int(s) for s in args.seeds.split(",")]
    variants = _variants(candidate, args.quick)
    runs = {name: [run_variant(seed, v) for seed in seeds] for name, v in variants}
    ref = runs["reference"]
    head = ("| variant | modes/field | dt [s] | stable dt [s] | us/step | us per 1e-4 s | "
            + " | ".join(f"{s} ext" for s in SHORT) + " | " + " | ".join(f"{s} rms" for s in SHORT)
            + " | max err | within 1 % |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for name, v in variants:
        err_e = np.max([np.abs(r["extreme"] / q["extreme"] - 1.0) for r, q in zip(runs[name], ref)], axis=0)
        sign_e = np.array([np.mean([r["extreme"][j] / q["extreme"][j] - 1.0 for r, q in zip(runs[name], ref)])
                           for j in range(len(INDICES))])
        err_r = np.max([np.abs(r["rms"] / q["rms"] - 1.0) for r, q in zip(runs[name], ref)], axis=0)
        worst = float(max(err_e.max(), err_r.max()))
        us = float(np.mean([r["us_per_step"] for r in runs[name]]))
        us_sim = float(np.mean([r["us_per_1e-4_s"] for r in runs[name]]))
        row = runs[name][0]
        cells = [name, str(row["modes"]), f"{row['dt']:.3g}", f"{row['dt_crit']:.3g}", f"{us:.0f}", f"{us_sim:.0f}"]
        cells += [f"{100 * np.sign(m) * e:+.1f} %" for m, e in zip(sign_e, err_e)]
        cells += [f"{100 * e:.1f} %" for e in err_r]
        cells += [f"{100 * worst:.1f} %", "yes" if worst <= 0.01 else "no"]
        lines.append("| " + " | ".join(cells) + " |")
        if args.json:
            print(json.dumps({"variant": name, **v, "dt": row["dt"], "modes": row["modes"], "dt_crit": row["dt_crit"],
                              "us_per_step": us, "us_per_1e-4_s": us_sim, "extreme_error": dict(zip(INDICES, err_e.tolist())),
                              "rms_error": dict(zip(INDICES, err_r.tolist())), "max_error": worst}), flush=True)
    text = "\n".join(lines)
    print(text)
    if args.markdown:
        with open(args.markdown, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
