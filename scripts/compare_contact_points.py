"""Study: single-point against multi-point contact, and the conformal flank patch against Hertz
ellipses on the flank, in coupled runs that reach two-point and flange contact.

    python scripts/compare_contact_points.py [--json]

Runs deterministic samples (rigid track, no irregularity, so that only the quasi-static curving
and the contact model act) of the shipped curves with ``contact.points: single`` and ``multi``
over the circular curve (and ``contact.flank: hertz`` against the default ``conformal`` with
every point):

* R = 7000 m, 175 mm cant at 350 km/h (configs/curve-7000-350kmh.yaml): the quasi-static
  offset sits at the tread-to-flange-root jump of the single point (about 4.3 mm);
* R = 700 m, 120 mm cant at 130 km/h (configs/curve-700-tight.yaml, cant deficiency): flange
  contact on the outer wheels.

and prints, per case and model, the largest wheel load, the spread (max - min) of the wheel load
of each wheel over the curve (the chatter of a jumping contact), the largest |H| and |Q/P| and
the number of two-point contacts seen at the output positions.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CASES = (
    ("R7000-350", "configs/curve-7000-350kmh.yaml", 350.0, 300.0),
    ("R700-130", "configs/curve-700-tight.yaml", 130.0, 150.0),
)


def run(path: str, speed_kmh: float, length: float, points: str, flank: str = "conformal") -> dict:
    from vtsafety import dynamics
    from vtsafety.config import Scenario, load_scenario
    from vtsafety.study import build_model, irregularity_grid

    data = load_scenario(ROOT / path).model_dump(mode="json")
    data["track"]["model"] = "rigid"
    data["solver"].update(evaluation_length=length, output_spacing=0.25)
    data["contact"]["points"] = points
    data["contact"]["flank"] = flank
    data["operation"]["speeds"] = [speed_kmh / 3.6]
    sc = Scenario.model_validate(data)
    model = build_model(sc)
    x = irregularity_grid(sc)
    res = dynamics.run_sample(model, x=x, rail_irregularity=np.zeros((4, x.size)), speed=speed_kmh / 3.6)
    ch = list(model.channels)
    h = res.histories
    p = np.array([h[ch.index(f"P_w{j}{s}")] for j in range(1, 5) for s in "LR"])
    hh = np.array([h[ch.index(f"H_ws{j}")] for j in range(1, 5)])
    qp = np.array([h[ch.index(f"QP_w{j}{s}")] for j in range(1, 5) for s in "LR"])
    return {"status": res.reason, "P_max_kN": float(np.nanmax(p) / 1e3),
            "P_spread_kN": float(np.nanmax(np.nanmax(p, axis=1) - np.nanmin(p, axis=1)) / 1e3),
            "H_max_kN": float(np.nanmax(np.abs(hh)) / 1e3), "QP_max": float(np.nanmax(np.abs(qp))),
            "H_extreme_kN": float(res.extreme_max[ch.index("wheelset_lateral_force")] / 1e3)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    out = {}
    for name, path, kmh, length in CASES:
        for points, flank in (("single", "conformal"), ("multi", "hertz"), ("multi", "conformal")):
            r = run(path, kmh, length, points, flank)
            out[f"{name}/{points}/{flank}"] = r
            print(f"{name:10s} {points:6s} {flank:9s}  {r['status']:4s}  P max {r['P_max_kN']:6.1f} kN  P spread "
                  f"{r['P_spread_kN']:6.2f} kN  |H| max {r['H_max_kN']:6.2f} kN (step-rate extreme "
                  f"{r['H_extreme_kN']:6.2f})  |Q/P| max {r['QP_max']:.3f}")
    if args.json:
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
