# %% [markdown]
# # A small running-safety study from Python
#
# The whole pipeline through `import vtsafety as vts`, then the paper's figures from the files
# with xarray and matplotlib. This is a [jupytext](https://jupytext.readthedocs.io) percent
# script: run it as a script (`python examples/small_study.py OUTDIR`) or open it as a notebook.
# The study is tiny (8 Sobol points, 60 m) so that it runs in seconds; scale `points` and the
# solver lengths up for a real one.

# %%
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; drop this line in a notebook
import matplotlib.pyplot as plt

import vtsafety as vts

out = Path(sys.argv[1] if len(sys.argv) > 1 and not sys.argv[1].startswith("-") else "small-study")
out.mkdir(exist_ok=True)

scenario = vts.scenario_from_text("""
name: small-study
irregularity: {spectrum: tbt3352, wavelength_min: 2 m, wavelength_max: 60 m, frequencies: 512, spacing: 0.25 m}
sampling: {method: sobol, points: 8, seed: 7}
operation: {speeds: [300 km/h, 350 km/h]}
solver: {time_step: auto, lead_in: 20 m, evaluation_length: 60 m, output_spacing: 0.5 m}
track: {rail_modes: paper}
""")

# %% [markdown]
# ## The pipeline: sample, simulate, evolve, report

# %%
vts.sample(scenario, out / "samples.h5", force=True)
run = vts.simulate(out / "samples.h5", out / "histories.h5", force=True)
print(f"{run.ok} samples ok, {run.failed} failed")
vts.evolve(out / "histories.h5", out / "evolution.h5", grid=128, force=True)
vts.report(out / "evolution.h5", out / "report", force=True)

# %% [markdown]
# ## Paper Fig. 13: equal-probability curves and reliability along the mileage

# %%
ev = vts.open_evolution(out / "evolution.h5")
node = ev["indices/load_reduction_left"].to_dataset()
fig, (a0, a1) = plt.subplots(2, 1, figsize=(8, 6), sharex=True, layout="constrained")
at = node.sel(speed_kmh=350)
a0.plot(at.position, at["mean"], color="black", label="mean")
for level in at.level.values:
    a0.plot(at.position, at["quantile_upper"].sel(level=level), label=f"F = {level:g}")
a0.set_ylabel("wheel load reduction ΔP/P")
a0.legend(fontsize="small")
a1.plot(at.position, at["reliability"])
a1.set_ylabel("P(ΔP/P ≤ limit)")
a1.set_xlabel("mileage [m]")
fig.savefig(out / "fig13_load_reduction_350kmh.png")

# %% [markdown]
# ## Paper Fig. 14: extreme values at 99.7 % against speed

# %%
fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
for name in ("load_reduction_left", "derailment_left"):
    q = ev[f"indices/{name}"]["extreme_quantile"].sel(level=0.997)
    ax.plot(q.speed_kmh, q, marker="o", label=name)
ax.set_xlabel("speed [km/h]")
ax.set_ylabel("99.7 % extreme value")
ax.legend()
fig.savefig(out / "fig14_extremes.png")

# %% [markdown]
# ## One sample's histories (xarray selection by name)

# %%
h = vts.open_histories(out / "histories.h5")
sample = h["histories"].sel(channel="derailment_left", point=0, speed_kmh=350)
fig, ax = plt.subplots(figsize=(8, 3), layout="constrained")
sample.plot(ax=ax)
fig.savefig(out / "sample_derailment_left.png")
print("table 3 minima:", ev["reliability_min"].sel(speed_kmh=350).values.round(4).tolist())
