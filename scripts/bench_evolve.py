"""Benchmark of `vts evolve`: 1000 points x 2000 output steps x 7 indices x one speed.

Synthetic band-limited random histories (sums of 40 random-phase cosines, wavelengths 5-120 m,
0.25 m output spacing) are written to a histories file and evolved by PDEM with the default
settings (superbee, 256 nodes, CFL 0.9).  Prints the wall time split into reading, GDEE and
writing, and with ``--json`` one JSON line.  Compilation is done (or loaded from the cache)
before timing and reported separately.  Then ``vts evolve`` runs on the same file in a fresh
process, whose peak resident memory is the figure for the command (the benchmark process
itself holds the synthetic histories).

    python scripts/bench_evolve.py [--points 1000] [--steps 2000] [--jobs 1] [--grid 256] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from _histories_factory import PAPER_CHANNELS, write_histories  # noqa: E402


def synthetic(n_point: int, n_pos: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    s = np.arange(n_pos) * 0.25
    scale = [0.1, 0.1, 0.05, 0.05, 4e3, 0.15, 0.3]
    h = np.zeros((1, n_point, 7, n_pos))
    for c in range(7):
        kap = 2 * np.pi / rng.uniform(5.0, 120.0, 40)
        ph = rng.uniform(0, 2 * np.pi, (n_point, 40))
        for m in range(40):
            h[0, :, c] += np.cos(kap[m] * s[None, :] + ph[:, m : m + 1])
        h[0, :, c] *= scale[c] / np.sqrt(20.0)
        if c < 4:
            h[0, :, c] += scale[c]  # load reduction / derailment: positive mean
    return h


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--grid", type=int, default=256)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--pdf-every", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    from vtsafety.pdem import evolution, store

    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "histories.h5"
        h = synthetic(args.points, args.steps)
        write_histories(src, histories=h, probability=np.full(args.points, 1.0 / args.points),
                        channels=PAPER_CHANNELS, positions=np.arange(args.steps) * 0.25)  # fmt: skip
        t0 = time.perf_counter()
        compile_s = store._warm_up()
        # split: GDEE alone on the in-memory data (same work as inside evolve_file)
        settings = evolution.GdeeSettings(n_grid=args.grid)
        t1 = time.perf_counter()
        substeps = 0
        for c in range(7):
            res = evolution.gdee_density(h[0, :, c], np.full(args.points, 1.0 / args.points),
                                         evolution.make_grid(h[0, :, c].min(), h[0, :, c].max(), args.grid, 0.1), settings)  # fmt: skip
            substeps += int(res.substeps.sum())
        gdee_s = time.perf_counter() - t1
        t2 = time.perf_counter()
        summary = store.evolve_file(src, Path(tmp) / "evolution.h5", grid=args.grid, jobs=args.jobs,
                                    pdf_every=args.pdf_every)  # fmt: skip
        total_s = time.perf_counter() - t2
        size = (Path(tmp) / "evolution.h5").stat().st_size
        del h, res
        cmd = [sys.executable, "-m", "vtsafety.cli.main", "evolve", str(src), "-o",
               str(Path(tmp) / "cli.h5"), "--jobs", str(args.jobs), "--grid", str(args.grid),
               "--pdf-every", str(args.pdf_every), "-q"]  # fmt: skip
        t3 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL)
        _, status, usage = os.wait4(proc.pid, 0)
        cli_s = time.perf_counter() - t3
        cli_rc = os.waitstatus_to_exitcode(status)
        cli_rss = usage.ru_maxrss / 1024.0  # KiB on Linux
    result = {
        "points": args.points, "steps": args.steps, "indices": 7, "grid": args.grid, "jobs": args.jobs,
        "compile_or_cache_load_s": round(compile_s, 3), "gdee_only_s": round(gdee_s, 3),
        "evolve_file_s": round(total_s, 3), "other_s": round(total_s - gdee_s / max(1, min(args.jobs, 7)), 3),
        "substeps": substeps, "ns_per_substep_point": round(1e9 * gdee_s / max(substeps, 1), 1),
        "output_mb": round(size / 2**20, 1), "min_mass": summary.min_mass,
        "input_mb": round(args.points * 7 * args.steps * 8 / 2**20, 1),
        "cli_wall_s": round(cli_s, 3), "cli_rc": cli_rc, "cli_peak_rss_mib": round(cli_rss, 1),
    }  # fmt: skip
    print(f"evolve {args.points} points x {args.steps} steps x 7 indices, grid {args.grid}, jobs {args.jobs}")
    print(f"  kernels compile/cache load {compile_s:.2f} s (not in the times below)")
    print(f"  GDEE alone (7 indices, serial): {gdee_s:.2f} s, {substeps} substeps, {result['ns_per_substep_point']} ns/substep")
    print(f"  evolve_file total: {total_s:.2f} s (GDEE + extreme value + statistics + read/write), output {result['output_mb']} MB")
    print(f"  min PDF mass {summary.min_mass:.6f}")
    print(f"  vts evolve in a fresh process: {cli_s:.2f} s (rc {cli_rc}), peak RSS {cli_rss:.0f} MiB "
          f"for {result['input_mb']} MB of index histories")
    if args.json:
        print(json.dumps(result))
    _ = t0


if __name__ == "__main__":
    main()
