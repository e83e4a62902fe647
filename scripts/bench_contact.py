"""Benchmark: full wheelset contact evaluations (geometry + normal + tangential) per second.

Calls ``wheelset_contact`` from a jitted loop, one core, with a slowly varying wheelset state
(lateral shift sweeping +/- ``--amplitude`` mm, default 5 (into the tread-to-flange-root region
of the default pair), yaw +/- 2 mrad) so that the search does real work, for the single-point
and the multi-point contact.  Compilation is done before timing.
With ``--flank hertz`` the flank points are Hertz ellipses instead of conformal patches (the
patch enters from 10 degrees of contact angle: sweeps beyond about 8.5 mm reach it here).
With ``--loaded`` the wheelset sits at the height and roll where it carries 140 kN at each shift
(as in a run) instead of a fixed height, at which the flange sinks far into the rail.
Usage: ``python scripts/bench_contact.py [--json] [--n N] [--amplitude MM] [--flank conformal|hertz] [--loaded]``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from vtsafety._jit import njit
from vtsafety.contact import (
    GEOMETRY_ONLINE,
    GEOMETRY_TABLE,
    N_DIAG,
    ContactParams,
    build_contact_model,
    wheelset_contact,
)


@njit
def _loop(cm, n, speed, amplitude, out_ws, out_rail, out_diag, pose_y, pose_z, pose_phi):
    ws = np.zeros(9)
    rail = np.zeros((2, 6))
    acc = 0.0
    for k in range(n):
        t = k / n
        ws[0] = amplitude * np.sin(2 * np.pi * 7.0 * t)
        if pose_y.size:  # the loaded wheelset's height and roll at this shift
            ws[1] = np.interp(ws[0], pose_y, pose_z)
            ws[2] = np.interp(ws[0], pose_y, pose_phi)
        else:
            ws[1] = -8.0e-5
        ws[3] = 0.002 * np.cos(2 * np.pi * 7.0 * t)
        ws[4] = 0.01
        wheelset_contact(cm, ws, rail, speed, out_ws, out_rail, out_diag)
        acc += out_ws[2]
    return acc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    ap.add_argument("--n", type=int, default=200_000, help="evaluations per mode")
    ap.add_argument("--amplitude", type=float, default=5.0, help="lateral sweep amplitude [mm]")
    ap.add_argument("--flank", choices=("conformal", "hertz"), default="conformal",
                    help="normal contact on the flange root and flank")
    ap.add_argument("--loaded", action="store_true",
                    help="the wheelset at the height and roll where it carries 140 kN at each shift (vts contact's "
                         "balance, conformal flank) instead of a fixed height of -0.08 mm, which sinks the flange "
                         "0.5-0.7 mm into the rail beyond 8.8 mm of shift")
    args = ap.parse_args()
    amp = args.amplitude * 1e-3
    out_ws, out_rail, out_diag = np.zeros(6), np.zeros((2, 4)), np.zeros((2, N_DIAG))
    result = {}
    cases = [(f"{g}/{p}", mode, p == "multi") for g, mode in (("table", GEOMETRY_TABLE), ("online", GEOMETRY_ONLINE))
             for p in ("single", "multi")]
    pose = (np.zeros(0), np.zeros(0), np.zeros(0))
    if args.loaded:
        from vtsafety.contact.characterise import _loaded

        cm_pose = build_contact_model("S1002CN", "CHN60", ContactParams(geometry_mode=GEOMETRY_TABLE,
                                                                        multi_point=True))
        grid = np.linspace(-amp, amp, 2 * int(round(args.amplitude / 0.01)) + 1)
        z = np.full(grid.size, np.nan)
        phi = np.full(grid.size, np.nan)
        centre = grid.size // 2
        for run in (range(centre, grid.size), range(centre - 1, -1, -1)):
            start = None if run.start == centre else (z[centre], phi[centre])
            for i in run:
                _, phi_i, _, ok, _, z_i = _loaded(cm_pose, float(grid[i]), 140e3, 0.0, start)
                if ok:
                    z[i], phi[i] = z_i, phi_i
                    start = (z_i, phi_i)
        ok = np.isfinite(z)
        pose = (grid[ok], z[ok], phi[ok])
    for label, mode, multi in cases:
        t0 = time.perf_counter()
        cm = build_contact_model("S1002CN", "CHN60", ContactParams(geometry_mode=mode, multi_point=multi,
                                                                   conformal=args.flank == "conformal"))
        build_s = time.perf_counter() - t0
        _loop(cm, 10, 97.2, amp, out_ws, out_rail, out_diag, *pose)  # compile (not timed)
        n = args.n if mode == GEOMETRY_TABLE else max(args.n // 5, 1000)
        t0 = time.perf_counter()
        _loop(cm, n, 97.2, amp, out_ws, out_rail, out_diag, *pose)
        dt = time.perf_counter() - t0
        result[label] = {"evaluations_per_s": n / dt, "us_per_evaluation": 1e6 * dt / n,
                         "model_build_s": build_s}
        if not args.json:
            print(f"{label:13s}: {n / dt:12,.0f} wheelset evaluations/s  ({1e6 * dt / n:6.2f} us each; "
                  f"model build {build_s:.2f} s incl. compilation)")
    if args.json:
        print(json.dumps({"benchmark": "contact", "amplitude_mm": args.amplitude, "flank": args.flank,
                          "loaded": args.loaded, **result}))


if __name__ == "__main__":
    main()
