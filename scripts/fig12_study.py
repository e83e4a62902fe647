"""The paper's Fig. 12 study: PDEM with 100, 500 and 1000 Sobol points against Monte Carlo.

    python scripts/fig12_study.py [--out runs/fig12] [--jobs 2] [--mc 5000] [--pdem 100,500,1000]
                                  [--evaluation-length 60] [--json]

Fig. 12 compares *sectional* cumulative probabilities: the distribution of each index at one
mileage section, over the random irregularities.  That distribution depends on the track
before the section (the lead-in, where the start transient dies out, and the irregularity the
vehicle has run over), not on how much track follows it, and the irregularity is stationary,
so a section 100 m + a few tens of metres into the run has the same distribution as one in the
middle of the paper's 1100 m.  The script therefore runs ``configs/paper-350kmh.yaml`` (PDEM)
and ``configs/paper-mcm.yaml`` (Monte Carlo, random-phase series) with the evaluation window
cut to ``--evaluation-length`` metres (everything else, the converged track model included, as
shipped): 1/7 of the paper's cost per sample, so the 6600 runs take about an hour on 2 cores.

It then runs ``vts report mc/evolution.h5 --compare pdem100/evolution.h5,...`` (the report's
Fig. 12 figure, the Monte Carlo CDF with its DKW band) and prints, per index, the largest
difference between each PDEM CDF and the Monte Carlo CDF at the section, beside the paper's
values and the Monte Carlo DKW 95 % band half-width.  Re-running resumes every stage.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
VTS = [sys.executable, "-m", "vtsafety.cli.main"]

# The paper's Fig. 12 discussion (section 3.2): max CDF difference to the 5000-sample MCM for
# 100 / 500 / 1000 PDEM points (load reduction rate and derailment coefficient).
PAPER = {"load_reduction": (0.068, 0.049, 0.033), "derailment": (0.075, 0.040, 0.029)}


def scenario(config: str, out: Path, evaluation_length: float) -> Path:
    data = yaml.safe_load((ROOT / "configs" / config).read_text())
    data["name"] = data["name"] + "-fig12"
    data.setdefault("solver", {})["evaluation_length"] = f"{evaluation_length:g} m"
    path = out / config.replace(".yaml", "-fig12.yaml")
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def run(cmd: list[str]) -> list[dict]:
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)}: failed ({proc.returncode}):\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "runs" / "fig12"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--mc", type=int, default=5000, help="Monte Carlo samples")
    ap.add_argument("--pdem", default="100,500,1000", help="comma list of PDEM point counts")
    ap.add_argument("--evaluation-length", type=float, default=60.0, help="metres after the 100 m lead-in")
    ap.add_argument("--json", action="store_true", help="print one JSON line with the stages and differences")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    pdem_cfg = scenario("paper-350kmh.yaml", out, args.evaluation_length)
    mc_cfg = scenario("paper-mcm.yaml", out, args.evaluation_length)
    counts = [int(c) for c in args.pdem.split(",")]
    result: dict = {"evaluation_length_m": args.evaluation_length, "stages": {}}
    runs = [(f"pdem{n}", pdem_cfg, n) for n in counts] + [(f"mc{args.mc}", mc_cfg, args.mc)]
    for label, cfg, n in runs:
        t0 = time.perf_counter()
        stages = run(VTS + ["run", str(cfg), "-o", str(out / label), "--jobs", str(args.jobs), "--points", str(n),
                            "--json", "-q"])
        result["stages"][label] = {s["stage"]: s["seconds"] for s in stages}
        print(f"{label}: {time.perf_counter() - t0:.0f} s "
              + ", ".join(f"{s['stage']} {s['status']} {s['seconds']:.1f} s" for s in stages), flush=True)
    mc_label = runs[-1][0]
    others = ",".join(str(out / label / "evolution.h5") for label, _, _ in runs[:-1])
    subprocess.run(VTS + ["report", str(out / mc_label / "evolution.h5"), "-o", str(out / "compare"),
                          "--compare", others, "--force", "-q"], check=True)
    summary = json.loads((out / "compare" / "summary.json").read_text())
    rows: dict[str, dict] = {}
    for comp in summary["comparisons"]:
        for r in comp["results"]:
            rows.setdefault(r["index"], {})[comp["points"]] = r
    print(f"\nMax |F_PDEM - F_MC| at the section s = {summary['comparisons'][0]['section_position_m']:g} m "
          f"(Monte Carlo {args.mc} samples)")
    print(f"{'index':24s} " + " ".join(f"{n:>7d}" for n in counts) + "   DKW 95 %   paper")
    result["differences"] = {}
    for name, by_n in rows.items():
        diffs = [by_n[n]["max_cdf_difference"] if n in by_n else float("nan") for n in counts]
        band = next(iter(by_n.values())).get("mc_cdf_band", float("nan"))
        key = "load_reduction" if "load_reduction" in name else "derailment" if "derailment" in name else None
        paper = " / ".join(f"{v:.3f}" for v in PAPER[key]) if key else ""
        print(f"{name:24s} " + " ".join(f"{d:7.3f}" for d in diffs) + f"   {band:8.3f}   {paper}")
        result["differences"][name] = {"points": counts, "max_cdf_difference": diffs, "mc_dkw95": band}
    if args.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
