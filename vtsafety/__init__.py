"""vtsafety: probabilistic running-safety evaluation of high-speed trains on slab track.

A nonlinear vehicle-track coupled model driven by random track irregularities, with the
probability density evolution method (PDEM) on top.  The command-line entry point is ``vts``;
the Python interface (:mod:`vtsafety.api`) is available from the package itself::

    import vtsafety as vts
    vts.sample(vts.load_scenario("configs/quickstart.yaml"), "samples.h5")
    ev = vts.open_evolution("evolution.h5")   # xarray.DataTree

The names are imported on first use, so that ``import vtsafety`` stays light.
"""

__version__ = "0.1.0"

_API = ("load_scenario", "scenario_from_text", "sample", "simulate", "evolve", "report", "open_samples",
        "open_histories", "open_evolution")


def __getattr__(name):
    if name in _API:
        from vtsafety import api

        return getattr(api, name)
    raise AttributeError(f"module 'vtsafety' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_API))


__all__ = ["__version__", *_API]
