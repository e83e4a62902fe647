"""Cost of the track part of one coupled time step (both rails, all modes, fasteners, slab and
supporting layer) with four moving wheelsets, on one core.

Per step: track_positions, track_predict, rails_at at the 4 wheelsets, track_update with the 4
wheelsets' loads (what the coupled loop calls).  Compilation happens before timing (the first
call) and is reported separately.  The steps are driven from Python, so each figure includes
numba's dispatch of four calls with the model NamedTuples (about 7 us each); the track's cost
inside the compiled coupled loop is in ``bench_solver.py`` ("rails", "slab/base").

    python scripts/bench_track.py [--steps N] [--modes-per-support F] [--window L] [--json]

``--window L``: a moving segment of L metres (transfers every ``--window-step`` metres are
part of the timed steps); the run length then no longer limits the number of steps.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="timed steps")
    parser.add_argument("--dt", type=float, default=1e-4, help="time step [s]")
    parser.add_argument("--speed", type=float, default=350.0, help="speed [km/h]")
    parser.add_argument("--run-length", type=float, default=400.0, help="run length the segment is sized for [m]")
    parser.add_argument("--modes-per-support", type=float, default=0.0,
                        help="rail modes per support (0: the default, half the supports)")
    parser.add_argument("--slab-model", default="crts2", help="crts2 or rigid")
    parser.add_argument("--window", type=float, default=0.0, help="moving segment length [m] (0: fixed)")
    parser.add_argument("--window-step", type=float, default=10.0, help="moving segment transfer step [m]")
    parser.add_argument("--json", action="store_true", help="also print one JSON line")
    args = parser.parse_args()

    t0 = time.perf_counter()
    from vtsafety.track import (
        TrackParams, build_track, new_track_state, rails_at, track_positions, track_predict,
        track_static, track_transfer, track_update,
    )

    params = TrackParams(run_length=args.run_length, slab_model=args.slab_model,
                         window_length=args.window, window_step=args.window_step)
    if args.modes_per_support > 0:
        n_sup = build_track(params).n_supports
        params = params._replace(n_rail_modes=int(round(args.modes_per_support * n_sup)))
    track = build_track(params)
    st = new_track_state(track)
    offsets = np.array([0.0, 2.5, 17.5, 20.0])
    x = np.empty(4)
    loads = np.zeros((4, 2, 4))
    loads[:, :, 1] = -70e3
    loads[:, 0, 0] = 5e3
    loads[:, 1, 0] = -5e3
    out = np.zeros((4, 2, 6))
    v = args.speed / 3.6
    dt = args.dt

    shift = [0.0]
    window_d = track.window_bays * track.spacing

    def step(n: int) -> None:
        c = 0.5 if n else 0.0
        track_predict(track, st, dt, c, c)
        track_positions(track, (n + 1) * dt * v + shift[0], offsets, x)
        rails_at(track, st, x, out)
        track_update(track, st, x, loads, dt)
        if window_d > 0.0 and x[0] >= track.x_start + window_d:
            track_transfer(track, st)
            shift[0] -= window_d

    track_positions(track, 0.0, offsets, x)
    track_static(track, st, x, loads)
    step(0)  # compiles (or loads from cache)
    t_compile = time.perf_counter() - t0
    n_steps = args.steps if window_d > 0.0 else min(args.steps, int(track.run_length / (v * dt)) - 1)
    t1 = time.perf_counter()
    for n in range(1, n_steps + 1):
        step(n)
    elapsed = time.perf_counter() - t1
    us = elapsed / n_steps * 1e6
    result = {
        "benchmark": "track_step",
        "us_per_step": round(us, 2),
        "steps": n_steps,
        "dt_s": dt,
        "speed_kmh": args.speed,
        "segment_m": track.length,
        "supports": track.n_supports,
        "rail_modes": track.n_modes,
        "slab_modes": track.n_slab_modes,
        "slab_model": args.slab_model,
        "window_m": args.window,
        "wheelsets": 4,
        "realtime_factor_track_only": round(dt / (elapsed / n_steps), 2),
        "setup_and_compile_s": round(t_compile, 2),
    }
    print(f"track part: {us:.1f} us/step ({track.n_supports} supports, {track.n_modes} rail modes x 3 "
          f"fields x 2 rails, {track.n_slab_modes} slab modes, {args.slab_model}), {n_steps} steps; "
          f"setup + compile {t_compile:.1f} s")
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    main()
