"""The default runner of ``vts simulate``: one sample through the coupled vehicle-track model.

A runner says which channels a scenario writes (:meth:`VehicleTrackRunner.channels`), checks
and compiles the model once in the parent, and runs one (point, speed) sample in a worker,
returning plain arrays and a status (never raising for a numerical failure of the sample).
``vts simulate`` accepts any object with the same methods (e.g. a synthetic runner in tests).
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from typing import Sequence

import numpy as np

from vtsafety.config import Scenario
from vtsafety.errors import ConfigError
from vtsafety.indices import CURVE_CHANNELS, INDICES
from vtsafety.samples import SampleSet

STATUS_NOT_RUN = 0
STATUS_OK = 1
STATUS_FAILED = 2


@dataclasses.dataclass(frozen=True)
class ChannelSpec:
    names: tuple[str, ...]
    units: tuple[str, ...]
    descriptions: tuple[str, ...]
    # per-sample scalars the runner returns as a 6th item of ``run``: (name, units, description)
    scalars: tuple[tuple[str, str, str], ...] = ()


SPERLING_SCALARS = (
    ("sperling_vertical", "", "Sperling ride index W_z, vertical, at the reference floor point (max over 5 s segments)"),
    ("sperling_lateral", "", "Sperling ride index W_z, lateral, at the reference floor point (max over 5 s segments)"),
)
#: Amplitude of the per-sample equivalent conicity [m] (UIC 519's reference amplitude)
CONICITY_AMPLITUDE = 0.003
CONICITY_SCALAR = ("equivalent_conicity", "",
                   "Equivalent conicity of the sample's wheel-rail pair (UIC 519 kinematic wavelength, 3 mm amplitude)")
#: Models and contact models a worker keeps (a chunk runs one point at its speeds in a row)
MODEL_CACHE = 2
CONTACT_CACHE = 4


def _contact_key(scenario: Scenario) -> str:
    """What the contact model depends on: the contact section, the wheel's nominal geometry and the
    rail's shear-centre depth."""
    import json

    g = scenario.vehicle.geometry
    return json.dumps([scenario.contact.model_dump(mode="json"), g.wheel_radius, g.contact_half_spacing,
                       scenario.track.rail.shear_centre_depth], sort_keys=True)


def _remember(cache: dict, key, value, size: int):
    cache.pop(key, None)
    cache[key] = value
    while len(cache) > size:
        cache.pop(next(iter(cache)))
    return value


class VehicleTrackRunner:
    """Runs one sample through the coupled vehicle-track model (the default runner).

    The model is built once per process from the scenario and cached; instances are small and
    picklable.  ``all_channels`` stores every channel whatever the scenario's ``output.channels``.
    """

    _cache: dict = {}
    _contacts: dict = {}
    _conicities: dict = {}

    def __init__(self, all_channels: bool = False):
        self.all_channels = all_channels

    def channels(self, scenario: Scenario) -> ChannelSpec:
        from vtsafety import dynamics
        from vtsafety.study import evaluation_params, line_model

        n_floor = len(evaluation_params(scenario).floor_points)
        all_names, all_units, all_desc = dynamics.channel_table(n_floor, curved=line_model(scenario).curved,
                                                                multi_point=scenario.contact.points == "multi")
        units = dict(zip(all_names, all_units))
        descriptions = dict(zip(all_names, all_desc))
        names = all_names
        if scenario.output.channels == "indices" and not self.all_channels:
            names = tuple(n for n in tuple(ix.name for ix in INDICES) + CURVE_CHANNELS if n in all_names)
        return ChannelSpec(
            names=names,
            units=tuple(units[n] for n in names),
            descriptions=tuple(descriptions[n] for n in names),
            scalars=SPERLING_SCALARS + ((CONICITY_SCALAR,) if scenario.uncertain is not None else ()),
        )

    def model(self, samples: SampleSet, k: int | None = None):
        """The coupled model of the sample set, or of point ``k`` when parameters are uncertain
        (built from the point's scenario; its contact model is shared by every point of the same
        contact geometry)."""
        from vtsafety.study import build_model

        if not samples.has_parameters or k is None:
            key = (samples.sha256, None)
            model = self._cache.get(key)
            if model is None:
                model = _remember(self._cache, key, build_model(samples.scenario), MODEL_CACHE)
            return model
        key = (samples.sha256, k)
        model = self._cache.get(key)
        if model is None:
            scenario = samples.point_scenario(k)
            model = _remember(self._cache, key, build_model(scenario, contact=self.contact(scenario)), MODEL_CACHE)
        return model

    @classmethod
    def release(cls) -> None:
        """Forget the models this process holds (their memory goes back before the next step)."""
        cls._cache.clear()
        cls._contacts.clear()
        cls._conicities.clear()

    def contact(self, scenario: Scenario):
        """The contact model of a scenario, built once per distinct contact geometry."""
        from vtsafety.study import contact_model

        key = _contact_key(scenario)
        cm = self._contacts.get(key)
        return cm if cm is not None else _remember(self._contacts, key, contact_model(scenario), CONTACT_CACHE)

    def conicity(self, scenario: Scenario) -> float:
        """Equivalent conicity of the scenario's wheel-rail pair (cached with its contact model)."""
        from vtsafety.contact.characterise import equivalent_conicity

        key = _contact_key(scenario)
        value = self._conicities.get(key)
        if value is None:
            value = _remember(self._conicities, key,
                              float(equivalent_conicity(self.contact(scenario), CONICITY_AMPLITUDE)), 64)
        return value

    def check(self, samples: SampleSet) -> None:
        """Build the model once in the parent and refuse a scenario it cannot run (e.g. a time step
        above the stability limit of the explicit integration), before any output is created."""
        try:
            self.model(samples)
        except ValueError as exc:
            where = "[solver -> time_step] " if "dt" in str(exc) else ""
            raise ConfigError(f"{where}{exc}") from None
        if samples.has_parameters:
            # the points at each parameter's extremes (a stiffer fastener lowers the time step's
            # stability limit): a model that cannot be built is refused here, not per sample
            value = samples.parameter_value
            for k in sorted({int(i) for j in range(value.shape[1]) for i in (value[:, j].argmin(), value[:, j].argmax())}):
                try:
                    self.model(samples, k)
                except ValueError as exc:
                    at = ", ".join(f"{p} = {v:g}" for p, v in zip(samples.parameter_names, value[k]))
                    raise ConfigError(f"[uncertain] point {k} ({at}): {exc}") from None

    def needs_compiling(self) -> bool:
        """True when the step kernels are not in numba's on-disk cache yet (a first run)."""
        from vtsafety._jit import cache_is_warm

        return not cache_is_warm("dynamics.kernel", "run_kernel")

    def warm_up(self, samples: SampleSet) -> None:
        """Compile (or load from the cache) every kernel once, in the parent, before a fan-out.

        Runs a 2 m sample on perfect track with a copy of the scenario, so that workers load the
        compiled code from the on-disk cache instead of racing to compile and write it.  On a
        first run with two cores or more, a helper process compiles the track's kernels while
        this one compiles the vehicle's and the contact's; the coupled loop, compiled last, loads
        both from the cache (the same machine code as compiling it all here, so the same results).
        """
        from vtsafety import dynamics
        from vtsafety.config import Scenario
        from vtsafety.study import build_model, irregularity_grid

        data = samples.scenario.model_dump(mode="json")
        data["solver"].update(lead_in=1.0, evaluation_length=2.0)
        tiny = Scenario.model_validate(data)
        helper = _start_compile_helper(tiny) if self.needs_compiling() and _cores() >= 2 else None
        try:
            model = build_model(tiny)
            x = irregularity_grid(tiny)
            speed = float(samples.scenario.operation.speeds[0])
            if helper is not None:
                dynamics.compile_kernels(model, x=x, speed=speed, part="forces")
                try:
                    helper.wait(timeout=HELPER_WAIT_S)
                except subprocess.TimeoutExpired:  # the run below compiles what is missing
                    pass
        finally:
            if helper is not None and helper.poll() is None:
                helper.kill()
                helper.wait()
        dynamics.run_sample(model, x=x, rail_irregularity=np.zeros((4, x.size)), speed=speed)

    def run(self, samples: SampleSet, k: int, speed: float, channels: Sequence[str]):
        from vtsafety import dynamics
        from vtsafety.study import irregularity_grid

        known = {}
        if samples.scenario.uncertain is not None:  # a property of the pair: kept even if the run fails
            known[CONICITY_SCALAR[0]] = self.conicity(samples.point_scenario(k))
        model = self.model(samples, k)
        x = irregularity_grid(samples.scenario)
        rail = samples.rail_irregularity(k, x)
        result = dynamics.run_sample(model, x=x, rail_irregularity=rail, speed=speed)
        if result.status != dynamics.RUN_OK:
            return result.status, result.reason or f"status {result.status}", None, None, None, known
        index = [model.channels.index(c) for c in channels]
        scalars = {"sperling_vertical": result.sperling_vertical, "sperling_lateral": result.sperling_lateral, **known}
        return STATUS_OK, "", result.histories[index], result.extreme_max[index], result.extreme_min[index], scalars


#: the longest wait [s] for the compile helper of a first run (it takes about half a minute)
HELPER_WAIT_S = 600.0


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - platforms without affinity
        return os.cpu_count() or 1


def _start_compile_helper(scenario: Scenario) -> subprocess.Popen | None:
    """A process that compiles the track's kernels for ``scenario`` into numba's cache (it
    inherits the cache folder through ``NUMBA_CACHE_DIR``); None if it cannot be started.  Its
    output is discarded: if it fails, the parent compiles those kernels itself."""
    code = "import sys; from vtsafety.runner import _compile_part; _compile_part(sys.stdin.read(), 'track')"
    try:
        proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
    except OSError:
        return None
    try:
        proc.stdin.write(scenario.model_dump_json().encode())
        proc.stdin.close()
    except OSError:  # it exited already
        pass
    return proc


def _compile_part(scenario_json: str, part: str) -> None:
    """The compile helper's work: one part of the kernels (:func:`vtsafety.dynamics.compile_kernels`)."""
    from vtsafety import dynamics
    from vtsafety.study import build_model, irregularity_grid

    scenario = Scenario.model_validate_json(scenario_json)
    dynamics.compile_kernels(build_model(scenario), x=irregularity_grid(scenario),
                             speed=float(scenario.operation.speeds[0]), part=part)


__all__ = ["SPERLING_SCALARS", "STATUS_FAILED", "STATUS_NOT_RUN", "STATUS_OK", "ChannelSpec", "VehicleTrackRunner"]
