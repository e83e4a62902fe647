"""Cost of the file layer (checksums, verification, uncached writes) in simulate and evolve.

The physics is replaced by the tests' synthetic runner (microseconds per sample), so that what is
timed is the writing of the histories file and its reading by ``vts evolve``.  The sizes are
those of the paper's study: 1100 m at 0.25 m (4401 positions) and 10 channels per sample.

    python scripts/bench_integrity.py [--points 256] [--speeds 2] [--repeat 3] [--json]

Run it once on the current tree and once on an older one (``PYTHONPATH=/path/to/old/tree``) to
compare; each run prints the median of ``--repeat`` timings and, with ``--json``, one JSON line.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from vtsafety.config import scenario_from_text  # noqa: E402
from vtsafety.samples import create_sample_set, write_samples  # noqa: E402
from vtsafety.simulate import STATUS_OK, ChannelSpec, output_positions, simulate_file  # noqa: E402

N_CHANNELS = 10


class WideRunner:
    """Ten channels derived from the sample's irregularity (cheap, deterministic)."""

    def channels(self, scenario):
        names = tuple(f"channel_{i}" for i in range(N_CHANNELS))
        return ChannelSpec(names, ("",) * N_CHANNELS, ("synthetic",) * N_CHANNELS)

    def run(self, samples, k, speed, channels):
        x = output_positions(samples.scenario)
        irr = samples.irregularity(k, x)
        base = np.abs(irr[0]) * 1e3 * speed / 100
        hist = np.vstack([base * (1 + 0.1 * i) for i in range(N_CHANNELS)])
        return STATUS_OK, "", hist, hist.max(axis=1), hist.min(axis=1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=256)
    ap.add_argument("--speeds", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    speeds = ", ".join(f"{300 + 25 * i} km/h" for i in range(args.speeds))
    scenario = scenario_from_text(f"""
name: bench-integrity
irregularity: {{wavelength_min: 2, wavelength_max: 80, frequencies: 512}}
sampling: {{method: sobol, points: {args.points}, seed: 3, probability_accuracy: 0.5}}
operation: {{speeds: [{speeds}]}}
solver: {{lead_in: 100, evaluation_length: 1100, output_spacing: 0.25}}
""")
    from vtsafety.pdem import evolve_file

    sim_t, evo_t = [], []
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        write_samples(create_sample_set(scenario), d / "samples.h5")
        for r in range(args.repeat):
            out, ev = d / f"h{r}.h5", d / f"e{r}.h5"
            t0 = time.perf_counter()
            simulate_file(d / "samples.h5", out, runner=WideRunner())
            sim_t.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            evolve_file(out, ev, grid=64, method="mc", indices=["channel_0", "channel_5"])
            evo_t.append(time.perf_counter() - t0)
            size = out.stat().st_size
    n = args.points * args.speeds
    sim, evo = statistics.median(sim_t), statistics.median(evo_t)
    result = {
        "benchmark": "integrity",
        "samples": n,
        "positions": 4401,
        "channels": N_CHANNELS,
        "histories_mib": round(size / 2**20, 1),
        "simulate_s": round(sim, 3),
        "simulate_ms_per_sample": round(1e3 * sim / n, 3),
        "evolve_s": round(evo, 3),
        "evolve_read_mib_per_s": round(size / 2**20 / evo, 1),
    }
    print(f"simulate (file layer only): {n} samples in {sim:.2f} s = {1e3 * sim / n:.2f} ms per sample "
          f"({result['histories_mib']} MiB histories)")
    print(f"evolve (Monte Carlo, 2 of {N_CHANNELS} channels): {evo:.2f} s")
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    main()
