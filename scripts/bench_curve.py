"""Benchmark: cost of the full model on a curve against the same model on tangent track.

    python scripts/bench_curve.py [--scenario configs/curve-7000-350kmh.yaml] [--length 300] [--repeat 3] [--json]

Runs the scenario's model (slab track, table contact, moving segment) on one core twice per
repeat -- once with the scenario's line, once with the line removed (tangent) -- over the same
run (the scenario's lead-in, over the entry transition, then ``--length`` metres of the curve;
the first representative point's irregularity),
and prints the wall time per time step and the real-time factor of each, and their ratio (the
issue's bar: a curve within 15 % of tangent track).  Compilation is excluded (a warm-up run of
each first).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "configs" / "curve-7000-350kmh.yaml"))
    ap.add_argument("--length", type=float, default=300.0, help="evaluation length [m]")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    from vtsafety.config import Scenario, load_scenario
    from vtsafety.dynamics import run_sample
    from vtsafety.samples import create_sample_set
    from vtsafety.study import build_model, irregularity_grid

    base = load_scenario(args.scenario)
    data = base.model_dump(mode="json")
    data["solver"].update(evaluation_length=args.length)
    data["sampling"].update(points=2)
    curved = Scenario.model_validate(data)
    tangent_data = dict(data)
    tangent_data["line"] = {}
    tangent = Scenario.model_validate(tangent_data)
    out = {}
    for name, sc in (("curve", curved), ("tangent", tangent)):
        model = build_model(sc)
        samples = create_sample_set(sc)
        x = irregularity_grid(sc)
        rail = samples.rail_irregularity(0, x)
        v = float(sc.operation.speeds[0])
        run_sample(model, x=x, rail_irregularity=rail, speed=v)  # warm-up (compilation)
        best = float("inf")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            r = run_sample(model, x=x, rail_irregularity=rail, speed=v)
            best = min(best, time.perf_counter() - t0)
        steps = (sc.run_length()) / (v * model.solver.dt)
        out[name] = {"status": r.reason, "wall_s": best, "us_per_step": best / steps * 1e6,
                     "rtf": sc.run_length() / v / best, "dt": model.solver.dt, "steps": steps}
        print(f"{name:8s} {best:7.2f} s  {out[name]['us_per_step']:6.2f} us/step  RTF {out[name]['rtf']:5.2f}  ({r.reason})")
    ratio = out["curve"]["us_per_step"] / out["tangent"]["us_per_step"]
    print(f"curve / tangent cost per step: {ratio:.3f}")
    out["ratio"] = ratio
    if args.json:
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
