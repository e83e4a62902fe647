"""Benchmark of the coupled vehicle-track solver: wall time per simulated second (one core).

Prints, for Δt = 1e-4 s (default) at 350 km/h on a TB/T 3352 irregularity sample (2-120 m):

* whole runs (``run_sample``, static start + lead-in + evaluation) on rigid track and on
  flexible track (rails on a rigid foundation; rails on CRTS II slab/base), with the profile
  contact (online search and table fast path) and the conical verification contact;
* the cost per time step of each part, from jitted loops that call only that part:
  vehicle (suspensions, dampers, gyroscopic terms), contact (4 wheelsets), rails (predict,
  rail heads at 4 wheelsets, fastener forces, modal accelerations), slab/base (the Newmark
  part: CRTS II minus rigid foundation), and the rest of a step of the full model (integrator,
  filters, index channels, output) as the difference to the full slab-track run.

Real-time factor RTF = simulated time / wall time (the project's target is >= 1, the issue's
bar >= 0.25).  Compilation is excluded (a warm-up run first; the first call says so).

    python scripts/bench_solver.py [--json] [--dt 1e-4] [--length 100]
    python scripts/bench_solver.py --paper [--window 160,250,400] [--seed 1] [--json]
    python scripts/bench_solver.py --scenario configs/paper-350kmh.yaml [--length 100] [--json]

``--scenario``: the same per-part profile for a scenario's own model as it ships (the converged
rail modes and their time step, its moving segment, its contact pairing and points), on one
deterministic sample of ``--length`` m after the scenario's lead-in.

``--paper``: only the paper's study layout (100 m lead-in + 1000 m evaluation at 350 km/h,
CRTS II slab track, table contact), on the fixed segment holding the whole run and on moving
segments of the ``--window`` lengths; prints their RTFs and, per safety index, how far each
moving segment's history is from the fixed one's (rms difference over the dynamic rms, and
the relative difference of the extreme); the JSON gains a ``paper`` object with all of it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from vtsafety._jit import njit
from vtsafety.contact.kernel import wheelset_contact
from vtsafety.line.kernels import N_FRAME
from vtsafety.track.kernels import rails_at, track_predict, track_update
from vtsafety.vehicle.forces import vehicle_forces


@njit
def _loop_vehicle(veh, X, V, u, speed, F, udot, work, n):
    fr = np.zeros((7, N_FRAME))
    for i in range(n):
        X[1] = 1e-9 * (i % 7)
        vehicle_forces(veh, X, V, u, speed, F, udot, work, fr, False)
    return F[1]


@njit
def _loop_contact(cm, ws, rail, speed, out_ws, out_rail, out_diag, n):
    acc = 0.0
    for i in range(n):
        for j in range(4):
            ws[0] = 1e-3 * np.sin(0.001 * i + j)
            wheelset_contact(cm, ws, rail, speed, out_ws, out_rail, out_diag)
            acc += out_ws[2]
    return acc


@njit
def _loop_track(tm, st, x_loads, loads, dt, speed, out, n):
    x0 = x_loads.copy()
    for i in range(n):
        track_predict(tm, st, dt, 0.5, 0.5)
        for j in range(4):
            x_loads[j] = x0[j] + speed * dt * i
        rails_at(tm, st, x_loads, out)
        track_update(tm, st, x_loads, loads, dt)
    return st.rail_x[1, 0, 0]


def _track_cost(params, dt: float, speed: float, steps: int) -> float:
    """Microseconds per step of the rails (and slab) alone: four wheelset loads of 57 kN per wheel
    moving over the segment of ``params`` from its static deflection."""
    from vtsafety.track import build_track, new_track_state, track_static

    tm = build_track(params)
    st = new_track_state(tm)
    x_loads = tm.x_start - np.array([0.0, 2.5, 17.5, 20.0])
    loads = np.zeros((4, 2, 4))
    loads[:, :, 1] = -57e3
    track_static(tm, st, x_loads, loads)
    out = np.zeros((4, 2, 6))
    _loop_track(tm, st, x_loads.copy(), loads, dt, speed, out, 10)
    return 1e6 * _time_call(lambda: _loop_track(tm, st, x_loads.copy(), loads, dt, speed, out, steps)) / steps


def _irregularity(length: float, seed: int = 1):
    from vtsafety.irregularity.spectra import tbt3352
    from vtsafety.irregularity.synthesis import amplitudes, frequency_grid, mc_phases, random_phase, rail_inputs

    grid = frequency_grid(2.0, 120.0, 4096)
    sigma = amplitudes(tbt3352(), grid)
    x = np.arange(0.0, length, 0.25)
    irr = random_phase(mc_phases(seed, 0, grid.n_omega), x, grid, sigma)
    return x, rail_inputs(irr)


def _time_call(fn, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _paper(args) -> int:
    from vtsafety.contact import ContactParams, build_contact_model
    from vtsafety.contact.model import GEOMETRY_TABLE
    from vtsafety.dynamics import SolverParams, build_model, run_sample
    from vtsafety.indices import PAPER_INDICES
    from vtsafety.track import TrackParams

    speed = args.speed_kmh / 3.6
    sp = SolverParams(dt=args.dt, lead_in=100.0, ramp_length=20.0, evaluation_length=1000.0)
    x, irr = _irregularity(sp.lead_in + sp.evaluation_length + 60.0, seed=args.seed)
    cm = build_contact_model(params=ContactParams(geometry_mode=GEOMETRY_TABLE))
    sim = (sp.lead_in + sp.evaluation_length) / speed
    windows = [float(w) for w in args.window.split(",") if w.strip()]
    cases = {"fixed": TrackParams()}
    for w in windows:
        cases[f"moving {w:g} m"] = TrackParams(window_length=w, window_step=args.window_step)
    results = {"dt": args.dt, "speed": speed, "simulated_s": sim, "seed": args.seed, "paper": {}}
    print(f"paper case: {sp.lead_in:g} m lead-in + {sp.evaluation_length:g} m at "
          f"{args.speed_kmh:g} km/h, slab track, table contact, dt = {args.dt:g} s (one core), "
          f"irregularity seed {args.seed}", file=sys.stderr)
    hist = {}
    channels = None
    for name, tp in cases.items():
        t0 = time.perf_counter()
        short = sp._replace(lead_in=20.0, evaluation_length=5.0)
        run_sample(build_model(contact=cm, track=tp, solver=short), x=x, rail_irregularity=irr,
                   speed=speed)  # warm-up (compile or cache load) on a short run
        model = build_model(contact=cm, track=tp, solver=sp)
        channels = list(model.channels)
        print(f"  {name}: warm-up {time.perf_counter() - t0:.1f} s", file=sys.stderr)
        res = run_sample(model, x=x, rail_irregularity=irr, speed=speed)
        tm = model.track_model
        hist[name] = res.histories
        results["paper"][name] = {"status": res.status, "wall_s": res.wall_time_s,
                                  "rtf": sim / res.wall_time_s, "segment_m": tm.length,
                                  "rail_modes": tm.n_modes,
                                  "us_per_step": 1e6 * res.wall_time_s * args.dt / sim}
        print(f"{name:15s} segment {tm.length:7.1f} m, {tm.n_modes:4d} rail modes: status "
              f"{res.status}, wall {res.wall_time_s:6.2f} s for {sim:.2f} s simulated, "
              f"RTF {sim / res.wall_time_s:5.2f} ({1e6 * res.wall_time_s * args.dt / sim:.1f} us/step)")
    if all(r["status"] == 0 for r in results["paper"].values()) and windows:
        # accuracy of the moving segment against the fixed one, per safety index: rms of the
        # difference over the rms of the fixed run's dynamic part, and the relative difference
        # of the extreme |value| over the 1000 m
        idx = [channels.index(n) for n in PAPER_INDICES]
        ref = hist["fixed"][idx]
        dyn = np.sqrt(np.mean((ref - ref.mean(axis=1, keepdims=True)) ** 2, axis=1))
        peak = np.abs(ref).max(axis=1)
        print("moving vs fixed segment, per index (" + ", ".join(PAPER_INDICES) + "):")
        for name in cases:
            if name == "fixed":
                continue
            h = hist[name][idx]
            rms = np.sqrt(np.mean((h - ref) ** 2, axis=1)) / dyn
            ext = np.abs(np.abs(h).max(axis=1) - peak) / peak
            results["paper"][name]["index_rms_difference"] = dict(zip(PAPER_INDICES, rms.tolist()))
            results["paper"][name]["index_extreme_difference"] = dict(zip(PAPER_INDICES, ext.tolist()))
            print(f"  {name:15s} rms diff / dynamic rms: " + " ".join(f"{v:6.4f}" for v in rms))
            print(f"  {'':15s} extreme rel. diff:      " + " ".join(f"{v:6.4f}" for v in ext))
    if args.json:
        print(json.dumps(results))
    return 0


def _scenario(args) -> int:
    """The per-part profile of a shipped scenario's own model (its rail modes, time step, moving
    segment and contact), on a run of ``--length`` m after the scenario's lead-in."""
    import yaml

    from vtsafety import study
    from vtsafety.config import load_scenario, scenario_from_text, scenario_to_yaml
    from vtsafety.contact.kernel import N_DIAG
    from vtsafety.dynamics import run_sample
    from vtsafety.samples import create_deterministic_set

    data = yaml.safe_load(scenario_to_yaml(load_scenario(args.scenario)))
    data["solver"]["evaluation_length"] = f"{args.length:g} m"
    scenario = scenario_from_text(yaml.safe_dump(data))
    model = study.build_model(scenario)
    x = study.irregularity_grid(scenario)
    rail = create_deterministic_set(scenario).rail_irregularity(0, x)
    speed = float(scenario.operation.speeds[0])
    dt = float(model.solver.dt)
    sim = scenario.run_length() / speed
    steps = sim / dt
    t0 = time.perf_counter()
    run_sample(model, x=x, rail_irregularity=rail, speed=speed)
    print(f"{args.scenario}: {scenario.solver.lead_in:g} m + {args.length:g} m at {3.6 * speed:g} km/h, "
          f"dt = {dt:.4g} s, {model.track_model.n_modes} rail modes, segment {model.track_model.length:g} m "
          f"(first call, compile or cache load: {time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    wall = min(run_sample(model, x=x, rail_irregularity=rail, speed=speed).wall_time_s for _ in range(args.repeat))
    parts = {}
    n = 20000
    X, V, u = np.zeros(35), np.zeros(35), np.zeros(4)
    _loop_vehicle(model.vehicle, X, V, u, speed, np.zeros(35), np.zeros(4), np.zeros(16), 10)
    parts["vehicle"] = 1e6 * _time_call(lambda: _loop_vehicle(model.vehicle, X, V, u, speed, np.zeros(35), np.zeros(4),
                                                              np.zeros(16), n)) / n  # fmt: skip
    ws = np.zeros(9)
    ws[1] = -1e-4
    args_c = (model.contact_profile, ws, np.zeros((2, 6)), speed, np.zeros(6), np.zeros((2, 4)), np.zeros((2, N_DIAG)))
    _loop_contact(*args_c, 10)
    parts["contact (4 wheelsets)"] = 1e6 * _time_call(lambda: _loop_contact(*args_c, n // 4)) / (n // 4)
    tp = study.track_params(scenario)._replace(run_length=scenario.run_length() + 5.0,
                                               vehicle_length=study.vehicle_length(scenario))
    cost = {name: _track_cost(variant, dt, speed, n // 4)
            for name, variant in (("rails", tp._replace(slab_model="rigid")), ("rails+slab", tp))}
    parts["rails (both, all modes, fasteners)"] = cost["rails"]
    parts["slab/base (Newmark part)"] = cost["rails+slab"] - cost["rails"]
    full = 1e6 * wall / steps
    parts["other (integrator, filters, channels, output, segment transfer; by difference)"] = (
        full - parts["vehicle"] - parts["contact (4 wheelsets)"] - cost["rails+slab"])
    print(f"full run: wall {wall:.3f} s for {sim:.3f} s simulated ({steps:.0f} steps): RTF {sim / wall:.2f}, "
          f"{full:.2f} us/step")
    for k, v in parts.items():
        print(f"  {k:72s} {v:8.2f} us/step")
    if args.json:
        print(json.dumps({"scenario": str(args.scenario), "dt": dt, "rail_modes": int(model.track_model.n_modes),
                          "segment_m": float(model.track_model.length), "wall_s": wall, "simulated_s": sim,
                          "rtf": sim / wall, "us_per_step": full, "parts_us_per_step": parts}))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="also print one JSON line")
    ap.add_argument("--dt", type=float, default=1e-4, help="time step [s]")
    ap.add_argument("--length", type=float, default=100.0, help="evaluation length [m]")
    ap.add_argument("--speed-kmh", type=float, default=350.0)
    ap.add_argument("--paper", action="store_true",
                    help="paper case only: 1100 m at 350 km/h on slab track, fixed vs moving segment")
    ap.add_argument("--window", default="250",
                    help="moving segment length(s) [m], comma-separated (with --paper)")
    ap.add_argument("--seed", type=int, default=1, help="irregularity sample seed (with --paper)")
    ap.add_argument("--window-step", type=float, default=10.0, help="moving segment transfer step [m]")
    ap.add_argument("--scenario", default=None,
                    help="profile this scenario's own model instead (e.g. configs/paper-350kmh.yaml): "
                         "its rail modes, time step and contact, --length m after its lead-in")
    ap.add_argument("--repeat", type=int, default=2, help="full runs timed (the best counts; with --scenario)")
    args = ap.parse_args(argv)
    if args.scenario:
        return _scenario(args)
    if args.paper:
        return _paper(args)

    from vtsafety.contact import ContactParams, build_contact_model
    from vtsafety.contact.model import GEOMETRY_TABLE
    from vtsafety.dynamics import SolverParams, build_model, run_sample
    from vtsafety.dynamics.conical import ConicalContact
    from vtsafety.track import TrackParams
    from vtsafety.vehicle import build_vehicle

    speed = args.speed_kmh / 3.6
    sp = SolverParams(dt=args.dt, lead_in=30.0, ramp_length=20.0, evaluation_length=args.length)
    x, irr = _irregularity(sp.lead_in + sp.evaluation_length + 60.0)
    contacts = {
        "profile-online": build_contact_model(),
        "profile-table": build_contact_model(params=ContactParams(geometry_mode=GEOMETRY_TABLE)),
        "conical": ConicalContact(),
    }
    tracks = {"rigid": None, "rails": TrackParams(slab_model="rigid"), "rails+slab": TrackParams()}
    results = {"dt": args.dt, "speed": speed, "runs": {}, "parts_us_per_step": {}}
    print(f"coupled solver benchmark: dt = {args.dt:g} s, V = {speed:.2f} m/s, "
          f"evaluation {args.length:g} m + lead-in {sp.lead_in:g} m (one core)", file=sys.stderr)
    print("compiling (first call) ...", file=sys.stderr)
    first = True
    for tname, tp in tracks.items():
        for cname, cm in contacts.items():
            model = build_model(contact=cm, track=tp, solver=sp)
            if first:
                t0 = time.perf_counter()
                run_sample(model, x=x, rail_irregularity=irr, speed=speed)
                print(f"  first call (compile or cache load): {time.perf_counter() - t0:.1f} s",
                      file=sys.stderr)
                first = False
            res = run_sample(model, x=x, rail_irregularity=irr, speed=speed)
            sim = (sp.lead_in + sp.evaluation_length) / speed
            wall = res.wall_time_s
            key = f"{tname}/{cname}"
            n_modes = 0 if model.track_kind == 0 else model.track_model.n_modes
            results["runs"][key] = {"status": res.status, "wall_s": wall, "simulated_s": sim,
                                    "wall_per_sim_s": wall / sim, "rtf": sim / wall,
                                    "rail_modes": n_modes}
            print(f"{key:28s} status {res.status}  wall {wall:7.3f} s for {sim:.3f} s simulated: "
                  f"{wall / sim:6.3f} s per simulated s, RTF {sim / wall:6.2f}"
                  + (f"  ({n_modes} rail modes)" if n_modes else ""))

    # parts
    n = 20000
    veh = build_vehicle()
    X = np.zeros(35)
    V = np.zeros(35)
    u = np.zeros(4)
    _loop_vehicle(veh, X, V, u, speed, np.zeros(35), np.zeros(4), np.zeros(16), 10)
    t = _time_call(lambda: _loop_vehicle(veh, X, V, u, speed, np.zeros(35), np.zeros(4), np.zeros(16), n))
    results["parts_us_per_step"]["vehicle"] = 1e6 * t / n
    from vtsafety.contact.kernel import N_DIAG

    for cname in ("profile-online", "profile-table"):
        cm = contacts[cname]
        ws = np.zeros(9)
        ws[1] = -1e-4
        rail = np.zeros((2, 6))
        args_c = (cm, ws, rail, speed, np.zeros(6), np.zeros((2, 4)), np.zeros((2, N_DIAG)))
        _loop_contact(*args_c, 10)
        t = _time_call(lambda: _loop_contact(*args_c, n // 4))
        results["parts_us_per_step"][f"contact ({cname}, 4 wheelsets)"] = 1e6 * t / (n // 4)
    run_len = sp.lead_in + sp.evaluation_length + 5.0
    track_costs = {}
    for tname in ("rails", "rails+slab"):
        track_costs[tname] = _track_cost(tracks[tname]._replace(run_length=run_len, vehicle_length=20.0),
                                         args.dt, speed, n // 4)
    results["parts_us_per_step"]["rails (both, all modes, fasteners)"] = track_costs["rails"]
    results["parts_us_per_step"]["slab/base (Newmark part)"] = track_costs["rails+slab"] - track_costs["rails"]
    # the rest of a step of the full model: integrator, filters, index channels, output sampling
    # (the full run's cost per step minus the parts timed alone; cache effects land here too)
    full = results["runs"]["rails+slab/profile-table"]["wall_per_sim_s"] * args.dt * 1e6
    parts = results["parts_us_per_step"]
    other = full - (parts["vehicle"] + parts["contact (profile-table, 4 wheelsets)"]
                    + track_costs["rails+slab"])
    results["parts_us_per_step"]["other (integrator, filters, channels, output; by difference)"] = other
    print(f"per-step cost of each part (dt = {args.dt:g} s; 1e4 steps = 1 simulated s):")
    for k, v in results["parts_us_per_step"].items():
        print(f"  {k:62s} {v:8.2f} us/step  = {v * 1e-6 / args.dt:6.3f} s per simulated s")
    if args.json:
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
