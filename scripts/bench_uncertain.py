"""Cost of uncertain parameters per sample: the model each point builds, and one paper sample.

Prints, for configs/paper-350kmh-uncertain.yaml (or a scenario given), on one core:

* ``vts sample``: the sample set with its probabilities under the joint density;
* the nominal model (contact table included), a point's model when its contact geometry is
  shared (vehicle and track parameters only), and a point's own contact model (a contact
  parameter: the back-to-back distance);
* one full sample through ``VehicleTrackRunner.run`` for the nominal scenario and for two
  points (their model built inside the timing), so the overhead per sample is the difference.

    python scripts/bench_uncertain.py [SCENARIO] [--points 128] [--json]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default=str(ROOT / "configs" / "paper-350kmh-uncertain.yaml"))
    ap.add_argument("--points", type=int, default=128)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    from vtsafety.config import load_scenario
    from vtsafety.runner import VehicleTrackRunner
    from vtsafety.samples import create_deterministic_set, create_sample_set
    from vtsafety.study import build_model, contact_model

    sc = load_scenario(args.scenario)
    t = time.perf_counter()
    ss = create_sample_set(sc, points=args.points)
    t_sample = time.perf_counter() - t

    vt = VehicleTrackRunner()
    speed = float(sc.operation.speeds[0])
    names = vt.channels(sc).names
    # warm-up: compile (or load) the kernels and the contact table code
    vt.warm_up(ss)

    t = time.perf_counter()
    nominal = contact_model(sc)
    t_contact = time.perf_counter() - t
    t = time.perf_counter()
    build_model(sc, contact=nominal)
    t_rest = time.perf_counter() - t

    det = create_deterministic_set(sc.model_copy(update={"uncertain": None}))
    VehicleTrackRunner.release()
    t = time.perf_counter()
    vt.run(det, 0, speed, names)
    t_nominal_run = time.perf_counter() - t  # includes the nominal model's build

    point_runs = []
    for k in (0, 1):
        VehicleTrackRunner.release()
        t = time.perf_counter()
        status = vt.run(ss, k, speed, names)[0]
        point_runs.append((time.perf_counter() - t, int(status)))

    out = {
        "scenario": sc.name, "points": ss.n_points, "parameters": len(ss.parameter_names),
        "sample_set_s": round(t_sample, 3), "contact_model_s": round(t_contact, 3),
        "model_without_contact_s": round(t_rest, 3), "nominal_sample_s": round(t_nominal_run, 2),
        "point_sample_s": [round(r[0], 2) for r in point_runs], "point_status": [r[1] for r in point_runs],
        "overhead_per_point_s": round(float(np.mean([r[0] for r in point_runs])) - t_nominal_run, 2),
    }
    print(f"{sc.name}: {ss.n_points} points in {8 + len(ss.parameter_names)} dimensions")
    print(f"  sample set (points + joint-density probabilities): {t_sample:.2f} s")
    print(f"  contact model (table): {t_contact:.2f} s; rest of a model: {t_rest:.2f} s")
    print(f"  one sample, nominal (model built inside): {t_nominal_run:.2f} s")
    print(f"  one sample, points 0 and 1 (own models): {', '.join(f'{r[0]:.2f} s' for r in point_runs)}")
    print(f"  overhead per point: {out['overhead_per_point_s']:+.2f} s")
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
