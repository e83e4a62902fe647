"""Study: does multi-point contact change a tangent-track PDEM study beyond its statistical noise?

    vts run single.yaml -o out-single -n 300 -j 2     # contact.points: single (the default)
    vts run multi.yaml  -o out-multi  -n 300 -j 2     # the same scenario with contact.points: multi
    python scripts/compare_points_pdem.py out-single out-multi [--json]

Both runs must use the same sample set (same sampling section and seed: the same Sobol points
and Voronoi probabilities), so that every sample meets the same irregularity in both models and
the comparison is paired.  Per index and speed it prints

* the probability-weighted mean of the extreme value W in either model and its change;
* the sampling noise of that mean, sqrt(sum_i P_i (W_i - mean)^2 / N) (the standard error a
  Monte Carlo estimate with N samples would have; a Sobol estimate is no noisier), and the
  change in units of it (|z| < 2: within the noise);
* the largest change of one sample's W (paired), and in how many samples it exceeds 1 % of the
  index's limit;
* the first-passage reliability P(W within the limit) of either model (the report's, from
  tables/reliability.csv) and the binomial noise sqrt(R (1 - R) / N) of such an estimate;
* the largest further-point load (P2 channels, multi-point run) over the samples, to show how
  often two-point contact occurred at all (stored with ``output.channels: all``; ``--rerun K``
  runs again, with every channel, the K samples whose wheelset lateral force changed most).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _histories(run: Path) -> dict:
    with h5py.File(run / "histories.h5", "r") as f:
        channels = [c.decode() if isinstance(c, bytes) else str(c) for c in f["channel"][()]]
        return {"channels": channels, "speeds": f["speed"][()], "ext": f["extreme_max"][()],
                "ext_min": f["extreme_min"][()], "p": f["probability"][()], "status": f["status"][()],
                "theta": f["theta"][()], "limit_upper": f["limit_upper"][()],
                "limit_lower": f["limit_lower"][()],
                "limit_kind": [k.decode() if isinstance(k, bytes) else str(k) for k in f["limit_kind"][()]]}


def _reliability(run: Path) -> dict:
    rows = {}
    with open(run / "report" / "tables" / "reliability.csv", newline="") as fh:
        for r in csv.DictReader(fh):
            rows[(r["index"], round(float(r["speed_kmh"]), 6))] = r
    return rows


def compare(single: Path, multi: Path) -> dict:
    from vtsafety.indices import BY_NAME, PAPER_INDICES
    from vtsafety.pdem.evolution import Limit, extreme_values

    a, b = _histories(single), _histories(multi)
    if not (np.array_equal(a["theta"], b["theta"]) and np.array_equal(a["p"], b["p"])):
        raise SystemExit("the two runs do not share one sample set (theta / probability differ)")
    ra, rb = _reliability(single), _reliability(multi)
    out = {"points": int(a["p"].size), "indices": []}
    p = a["p"] / a["p"].sum()
    n = p.size
    p2 = [c for c in b["channels"] if c.startswith("P2_")]
    for s, v in enumerate(a["speeds"]):
        ok = (a["status"][s] == 1) & (b["status"][s] == 1)
        entry_speed = round(float(v) * 3.6, 6)
        if p2:
            k2 = [b["channels"].index(c) for c in p2]
            p2max = b["ext"][s][:, k2].max(axis=1)
            out.setdefault("two_point", []).append({
                "speed_kmh": entry_speed, "samples_with_P2_above_1kN": int(np.sum(p2max > 1e3)),
                "largest_P2_kN": float(np.nanmax(p2max) / 1e3)})
        for name in PAPER_INDICES:
            ix = BY_NAME[name]
            ca, cb = a["channels"].index(name), b["channels"].index(name)
            limit = Limit(a["limit_kind"][ca], float(a["limit_lower"][ca]), float(a["limit_upper"][ca]))
            wa = extreme_values(a["ext"][s, :, ca], a["ext_min"][s, :, ca], limit)
            wb = extreme_values(b["ext"][s, :, cb], b["ext_min"][s, :, cb], limit)
            if name == "wheelset_lateral_force" and s == 0:
                out["_dH"] = np.where(ok, wb - wa, 0.0).tolist()
            w = p[ok] / p[ok].sum()
            ma, mb = float(np.sum(w * wa[ok])), float(np.sum(w * wb[ok]))
            se = float(np.sqrt(np.sum(w * (wa[ok] - ma) ** 2) / ok.sum()))
            d = wb[ok] - wa[ok]
            rel_a = ra.get((name, entry_speed), {})
            rel_b = rb.get((name, entry_speed), {})
            r_a = float(rel_a.get("first_passage_reliability", "nan") or "nan")
            r_b = float(rel_b.get("first_passage_reliability", "nan") or "nan")
            r_mid = 0.5 * (r_a + r_b)
            out["indices"].append({
                "index": name, "speed_kmh": entry_speed, "units": ix.units, "ok_samples": int(ok.sum()),
                "mean_single": ma, "mean_multi": mb, "change": mb - ma, "noise": se,
                "z": (mb - ma) / se if se > 0 else float("nan"),
                "largest_sample_change": float(np.max(np.abs(d))),
                "samples_changed_over_1pct_of_limit": int(np.sum(np.abs(d) > 0.01 * abs(limit.upper))),
                "limit": limit.upper, "reliability_single": r_a, "reliability_multi": r_b,
                "reliability_noise": float(np.sqrt(max(r_mid * (1 - r_mid), 1.0 / n) / n)),
            })
    return out


def rerun_two_point(multi: Path, res: dict, k: int) -> list[dict]:
    """Run again the ``k`` samples of the first speed whose H extreme changed most, multi-point
    model with every channel: their largest further-point load P2 and its wheel."""
    from vtsafety.runner import STATUS_OK, VehicleTrackRunner
    from vtsafety.samples import read_samples

    a = _histories(multi)
    samples = read_samples(multi / "samples.h5")
    runner = VehicleTrackRunner(all_channels=True)
    names = runner.channels(samples.scenario).names
    p2 = [n for n in names if n.startswith("P2_")]
    order = np.argsort(-np.abs(np.asarray(res["_dH"])))[:k]
    out = []
    for i in order:
        result = runner.run(samples, int(i), float(a["speeds"][0]), p2)
        if result[0] != STATUS_OK:
            out.append({"sample": int(i), "failed": result[1]})
            continue
        ext = result[3]
        out.append({"sample": int(i), "change_of_H_N": float(res["_dH"][i]),
                    "largest_P2_kN": float(np.max(ext) / 1e3), "wheel": p2[int(np.argmax(ext))][3:]})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("single", type=Path)
    ap.add_argument("multi", type=Path)
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    ap.add_argument("--rerun", type=int, default=0, metavar="K",
                    help="run again the K samples whose H changed most, with every channel (P2)")
    args = ap.parse_args()
    res = compare(args.single, args.multi)
    if args.rerun:
        res["rerun"] = rerun_two_point(args.multi, res, args.rerun)
    res.pop("_dH", None)
    if args.json:
        print(json.dumps(res))
        return
    print(f"{res['points']} points, paired (same sample set)")
    for t in res.get("two_point", []):
        print(f"{t['speed_kmh']:g} km/h: {t['samples_with_P2_above_1kN']} samples with a further-point load above "
              f"1 kN, largest {t['largest_P2_kN']:.2f} kN")
    for r in res.get("rerun", []):
        if "failed" in r:
            print(f"sample {r['sample']}: failed on the rerun ({r['failed']})")
            continue
        print(f"sample {r['sample']}: H changed by {r['change_of_H_N'] / 1e3:+.2f} kN, largest further-point "
              f"load {r['largest_P2_kN']:.2f} kN ({r['wheel']})")
    print(f"{'index':24s} {'km/h':>5s} {'mean single':>12s} {'mean multi':>12s} {'change':>10s} {'noise':>10s} "
          f"{'z':>6s} {'max |dW|':>10s} {'R single':>9s} {'R multi':>9s} {'R noise':>8s}")
    for e in res["indices"]:
        print(f"{e['index']:24s} {e['speed_kmh']:5.0f} {e['mean_single']:12.5g} {e['mean_multi']:12.5g} "
              f"{e['change']:10.3g} {e['noise']:10.3g} {e['z']:6.2f} {e['largest_sample_change']:10.3g} "
              f"{e['reliability_single']:9.5f} {e['reliability_multi']:9.5f} {e['reliability_noise']:8.5f}")


if __name__ == "__main__":
    main()
