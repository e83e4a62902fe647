"""The sample set of a study: representative points, their probabilities, and the irregularities.

:func:`create_sample_set` draws the points of a scenario and :func:`write_samples` stores them in
``samples.h5``; :func:`read_samples` loads them back into a small, picklable :class:`SampleSet`
that can rebuild every irregularity sample exactly (:meth:`SampleSet.irregularity`).

samples.h5 layout (root attributes as in :mod:`vtsafety.io.hdf5`, ``vts_kind = "samples"``):

=================  ==============================  =========  ===========================================
dataset            dims                            units      content
=================  ==============================  =========  ===========================================
``point``          point                           -          representative point index k
``variable``       variable                        -          names of the 8 random variables
``component``      component                       -          vertical, alignment, cross_level, gauge
``frequency``      frequency                       1/m        spatial frequency grid f_k
``xy``             xy                              -          "X", "Y" (the two variables of a component)
``theta``          point, variable                 rad        the points theta_k in [0, 2 pi)^8
``probability``    point                           -          assigned probability P_k (sum 1)
``mapping``        component, xy, frequency        -          the fixed random one-to-one mapping
``sigma``          component, frequency            m          amplitudes sigma_k of the series
``parameter``      parameter                       -          scenario paths of the uncertain parameters
``parameter_value`` point, parameter               see units  each point's parameter values (SI)
``parameter_units`` parameter                      -          SI unit of each parameter
``parameter_z``    point, parameter                -          their standard normal coordinates z = L Φ⁻¹(u)
=================  ==============================  =========  ===========================================

The four ``parameter*`` datasets exist only for a scenario with an ``uncertain`` section: its
points then lie in 8 + m dimensions (the first eight the irregularity's angles, the others the
parameters, :mod:`vtsafety.uncertain`), and ``probability`` is the Voronoi-cell probability under
the joint density, not the uniform one.

Root attributes also hold ``sampling_method`` (sobol | mc), ``synthesis`` (random_function |
random_phase), ``n_points``, ``probability_rel_error``, ``seed`` and ``synthesis_origin_m`` (the
series are evaluated at x + origin, away from the in-phase peak at 0; see
:mod:`vtsafety.irregularity.synthesis`).  For ``random_phase``
synthesis the phases of sample k are re-derived from the seed and k, never stored.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from vtsafety.config import Scenario, scenario_from_text, scenario_to_yaml
from vtsafety.errors import StoreError
from vtsafety.io import hdf5 as h5io

COMPONENTS = ("vertical", "alignment", "cross_level", "gauge")
VARIABLES = tuple(f"theta_{c}_{xy}" for c in COMPONENTS for xy in ("X", "Y"))


@dataclasses.dataclass(frozen=True)
class SampleSet:
    """Everything needed to rebuild the irregularity of any sample (small and picklable)."""

    scenario: Scenario
    scenario_yaml: str
    method: str
    synthesis: str
    seed: int
    theta: np.ndarray  # float64[n_point, 8] [rad]
    probability: np.ndarray  # float64[n_point]
    mapping: np.ndarray  # int64[4, 2, n_omega]
    frequency: np.ndarray  # float64[n_omega] [1/m]
    sigma: np.ndarray  # float64[4, n_omega] [m]
    probability_rel_error: float
    sha256: str
    measured: np.ndarray | None = None  # float64[5, n]: mileage [m] + the four components [m]
    parameter_names: tuple[str, ...] = ()  # scenario paths of the uncertain parameters
    parameter_units: tuple[str, ...] = ()  # their SI units
    parameter_value: np.ndarray | None = None  # float64[n_point, n_parameter] (SI)
    parameter_z: np.ndarray | None = None  # float64[n_point, n_parameter] standard normal coordinates

    @property
    def n_points(self) -> int:
        return int(self.theta.shape[0])

    @property
    def has_parameters(self) -> bool:
        return bool(self.parameter_names)

    def point_scenario(self, k: int) -> Scenario:
        """The deterministic scenario of point ``k``: the scenario with the point's parameter values
        (the scenario itself when nothing is uncertain)."""
        if not self.has_parameters:
            return self.scenario
        if not 0 <= k < self.n_points:
            raise IndexError(f"point {k} is outside 0..{self.n_points - 1}")
        return with_parameters(self.scenario, self.parameter_names, self.parameter_value[k])

    def limits(self) -> dict[str, float]:
        """The safety limits of the study: the scenario's, or with uncertain parameters the lowest
        over the points (a limit that depends on a parameter, e.g. the 10 kN + P0/3 rule on the
        car-body mass, is taken at its strictest, never at a point's own more lenient value)."""
        if not self.has_parameters:
            return self.scenario.limits()
        out: dict[str, float] = {}
        for k in range(self.n_points):
            for name, value in self.point_scenario(k).limits().items():
                out[name] = min(out.get(name, value), value)
        return out

    def grid(self):
        """The frequency grid as the synthesis library's :class:`FrequencyGrid`."""
        from vtsafety.irregularity.synthesis import frequency_grid

        irr = self.scenario.irregularity
        return frequency_grid(irr.wavelength_min, irr.wavelength_max, irr.frequencies)

    def irregularity(self, k: int, x: np.ndarray) -> np.ndarray:
        """The four irregularity components of sample ``k`` at running positions ``x`` [m].

        Returns float64[4, n_x] [m] (vertical, alignment, cross_level, gauge), scaled and with
        disabled components zeroed as the scenario says.
        """
        from vtsafety.irregularity import synthesis

        if not 0 <= k < self.n_points:
            raise IndexError(f"point {k} is outside 0..{self.n_points - 1}")
        cfg = self.scenario.irregularity
        if self.synthesis == "measured":
            mileage, values = self.measured[0], self.measured[1:]
            s = x + measured_offset(self.scenario, mileage)
            if s[0] < mileage[0] - 1e-9 or s[-1] > mileage[-1] + 1e-9:
                raise ValueError(f"the measured irregularity covers {mileage[0]:g}..{mileage[-1]:g} m, "
                                 f"running positions need {s[0]:g}..{s[-1]:g} m")
            irr = np.vstack([np.interp(s, mileage, v) for v in values])
            return irr * cfg.scale
        grid = self.grid()
        if self.synthesis == "random_function":
            irr = synthesis.random_function(self.theta[k], x, grid, self.sigma, self.mapping)
        else:
            phases = synthesis.mc_phases(self.seed, k, self.frequency.size)
            irr = synthesis.random_phase(phases, x, grid, self.sigma)
        irr = irr * cfg.scale
        for i, name in enumerate(COMPONENTS):
            if name not in cfg.components:
                irr[i] = 0.0
        return irr

    def rail_irregularity(self, k: int, x: np.ndarray) -> np.ndarray:
        """Rail-head inputs of sample ``k``: float64[4, n_x] (left/right vertical, left/right lateral) [m]."""
        from vtsafety.irregularity.synthesis import rail_inputs

        return rail_inputs(self.irregularity(k, x))


def with_parameters(scenario: Scenario, names, values) -> Scenario:
    """``scenario`` with the fields at the dotted paths ``names`` set to ``values`` (SI) and no
    ``uncertain`` section: a deterministic scenario, validated again."""
    data = scenario.model_dump(mode="json")
    data.pop("uncertain", None)
    for path, value in zip(names, values):
        node = data
        *parents, leaf = path.split(".")
        for part in parents:
            node = node[part]
        node[leaf] = float(value)
    return Scenario.model_validate(data)


def _parameter_points(scenario: Scenario, n: int, method: str, points_seed: int, probe_seed: int):
    """Points in 8 + m dimensions: angles [n, 8], parameter values and standard normal
    coordinates [n, m], probabilities under the joint density and their relative error."""
    from vtsafety import sampling, uncertain
    from vtsafety.errors import ConfigError

    unc = scenario.uncertain
    m = len(unc.parameters)
    factor = uncertain.correlation_factor(unc.correlation, m)
    if method == "sobol":
        pts = sampling.sobol_points(n, seed=points_seed, dim=8 + m)
    else:
        pts = sampling.mc_points(n, seed=points_seed, dim=8 + m)
    theta = np.ascontiguousarray(pts[:, :8])
    # the unit-cube coordinates of the parameters; never exactly 0 or 1 (infinite z)
    u = np.clip(pts[:, 8:] / sampling.TWO_PI, 2.0**-53, 1.0 - 2.0**-53)
    z = uncertain.standard_coordinates(u, factor)
    values = uncertain.parameter_values(z, unc.distributions())
    if method == "sobol":
        probability, rel_error = uncertain.joint_probabilities(
            theta, z, factor, seed=probe_seed, rel_error=scenario.sampling.probability_accuracy)
    else:
        probability, rel_error = sampling.mc_probabilities(n), 0.0
    names = unc.names()
    for k in range(n):
        try:
            with_parameters(scenario, names, values[k])
        except Exception as exc:  # a cross-field rule the single bounds could not see
            raise ConfigError(f"[uncertain] point {k} ({', '.join(f'{p} = {v:g}' for p, v in zip(names, values[k]))}) "
                              f"gives an invalid scenario: {exc}") from None
    return theta, values, z, probability, rel_error


def measured_offset(scenario: Scenario, mileage: np.ndarray) -> float:
    """Mileage of running distance 0 in a measured record: the record's start is where the
    trailing wheelset stands at the start of the run (the start of the irregularity grid)."""
    from vtsafety.study import irregularity_grid

    return float(mileage[0] - irregularity_grid(scenario)[0])


def create_deterministic_set(scenario: Scenario) -> SampleSet:
    """A one-sample set for a deterministic run: the scenario's measured irregularity file
    (``irregularity.measured_file``, band-limited to the scenario's wavelength band) or, without
    one, a single random-phase realisation drawn from the scenario seed."""
    from vtsafety.errors import ConfigError
    from vtsafety.irregularity import synthesis
    from vtsafety.irregularity.measured import read_measured_csv
    from vtsafety.irregularity.spectra import get_spectrum
    from vtsafety.study import irregularity_grid

    irr = scenario.irregularity
    yaml_text = scenario_to_yaml(scenario)
    grid = synthesis.frequency_grid(irr.wavelength_min, irr.wavelength_max, irr.frequencies)
    common = dict(scenario=scenario, scenario_yaml=yaml_text, seed=scenario.sampling.seed,
                  theta=np.zeros((1, 8)), probability=np.ones(1), frequency=np.asarray(grid.f, dtype=np.float64),
                  probability_rel_error=0.0, sha256=h5io.sha256_text(yaml_text))
    if irr.measured_file:
        record = read_measured_csv(irr.measured_file)
        x = irregularity_grid(scenario)
        need = float(x[-1] - x[0])
        have = float(record.mileage[-1] - record.mileage[0])
        if have < need:
            raise ConfigError(f"[irregularity -> measured_file] {irr.measured_file} covers {have:.1f} m; "
                              f"the run needs {need:.1f} m (lead-in + evaluation + vehicle length + margins)")
        values = record.resample(record.mileage, wavelength_min=irr.wavelength_min)
        measured = np.vstack([record.mileage, values])
        return SampleSet(method="measured", synthesis="measured", mapping=np.zeros((4, 2, grid.f.size), dtype=np.int64),
                         sigma=np.zeros((4, grid.f.size)), measured=measured, **common)
    sigma = synthesis.amplitudes(get_spectrum(irr.spectrum), grid, irr.components)
    return SampleSet(method="mc", synthesis="random_phase", mapping=np.zeros((4, 2, grid.f.size), dtype=np.int64),
                     sigma=np.ascontiguousarray(sigma), **common)


def create_sample_set(scenario: Scenario, *, points: int | None = None, method: str | None = None,
                      seed: int | None = None) -> SampleSet:
    """Draw the representative points of ``scenario`` (options override the scenario's sampling)."""
    from vtsafety import sampling
    from vtsafety.irregularity import synthesis
    from vtsafety.irregularity.spectra import get_spectrum

    cfg = scenario.sampling
    updates = {}
    if points is not None:
        updates["points"] = points
    if method is not None:
        updates["method"] = method
    if seed is not None:
        updates["seed"] = seed
    if updates:
        data = scenario.model_dump(mode="json")
        data["sampling"].update(updates)
        scenario = Scenario.model_validate(data)
        cfg = scenario.sampling
    irr = scenario.irregularity
    grid = synthesis.frequency_grid(irr.wavelength_min, irr.wavelength_max, irr.frequencies)
    spectrum = get_spectrum(irr.spectrum)
    sigma = synthesis.amplitudes(spectrum, grid, irr.components)
    seq = np.random.SeedSequence(cfg.seed)
    mapping_seed, points_seed, probe_seed = (int(s.generate_state(1, np.uint64)[0]) for s in seq.spawn(3))
    mapping = synthesis.random_mapping(mapping_seed, grid.f.size)
    extra = {}
    if scenario.uncertain is not None:
        theta, values, z, probability, rel_error = _parameter_points(scenario, cfg.points, cfg.method,
                                                                     points_seed, probe_seed)
        synthesis_kind = "random_function" if cfg.method == "sobol" else "random_phase"
        extra = dict(parameter_names=scenario.uncertain.names(), parameter_units=scenario.uncertain.units(),
                     parameter_value=np.ascontiguousarray(values), parameter_z=np.ascontiguousarray(z))
    elif cfg.method == "sobol":
        theta = sampling.sobol_points(cfg.points, seed=points_seed)
        probability, rel_error = sampling.voronoi_probabilities(
            theta, seed=probe_seed, rel_error=cfg.probability_accuracy
        )
        synthesis_kind = "random_function"
    else:
        theta = sampling.mc_points(cfg.points, seed=points_seed)
        probability = sampling.mc_probabilities(cfg.points)
        rel_error = 0.0
        synthesis_kind = "random_phase"
    yaml_text = scenario_to_yaml(scenario)
    return SampleSet(
        scenario=scenario,
        scenario_yaml=yaml_text,
        method=cfg.method,
        synthesis=synthesis_kind,
        seed=cfg.seed,
        theta=np.ascontiguousarray(theta, dtype=np.float64),
        probability=np.ascontiguousarray(probability, dtype=np.float64),
        mapping=np.ascontiguousarray(mapping, dtype=np.int64),
        frequency=np.asarray(grid.f, dtype=np.float64),
        sigma=np.ascontiguousarray(sigma, dtype=np.float64),
        probability_rel_error=float(rel_error),
        sha256=h5io.sha256_text(yaml_text),
        **extra,
    )


def write_samples(samples: SampleSet, path: str | Path, *, force: bool = False) -> Path:
    """Write ``samples.h5`` atomically (an existing file is replaced only with ``force``)."""
    path = Path(path)
    with h5io.atomic_output(path, force=force, kind="samples") as f:
        h5io.write_provenance(f, kind="samples", scenario_yaml=samples.scenario_yaml, seed=samples.seed)
        f.attrs["sampling_method"] = samples.method
        f.attrs["synthesis"] = samples.synthesis
        f.attrs["n_points"] = samples.n_points
        f.attrs["probability_rel_error"] = samples.probability_rel_error
        grid = samples.grid()
        f.attrs["synthesis_origin_m"] = grid.synthesis_origin
        f.attrs["synthesis_note"] = (
            "irregularity(x) = sum_k sigma_k [cos(2 pi f_k s) X_k + sin(2 pi f_k s) Y_k], s = x + synthesis_origin_m; "
            "random_function: X_k = cas(n Theta_X), Y_k = cas(n Theta_Y) with n = mapping[component, xy, k]; "
            "random_phase: sqrt(2) sigma_k cos(2 pi f_k s + phi_k), phases from the seed and the sample index"
        )
        h5io.add_dimension(f, "point", np.arange(samples.n_points, dtype=np.int64), units="",
                           description="Representative point index k")
        h5io.add_dimension(f, "variable", np.array(VARIABLES, dtype=h5io.STRING_DTYPE), units="",
                           description="The 8 random variables: two (X, Y) per irregularity component")
        h5io.add_dimension(f, "component", np.array(COMPONENTS, dtype=h5io.STRING_DTYPE), units="",
                           description="Irregularity components")
        h5io.add_dimension(f, "frequency", samples.frequency, units="1/m",
                           description="Spatial frequency grid of the series")
        h5io.add_dimension(f, "xy", np.array(["X", "Y"], dtype=h5io.STRING_DTYPE), units="",
                           description="The two orthonormal variable families of a component (eq. 48)")
        h5io.add_dataset(f, "theta", samples.theta, units="rad", dims=("point", "variable"),
                         description="Representative points theta_k in [0, 2 pi)^8")
        h5io.add_dataset(f, "probability", samples.probability, units="", dims=("point",),
                         description="Assigned probability P_k of each point (Voronoi cell; 1/N for Monte Carlo)")
        h5io.add_dataset(f, "mapping", samples.mapping, units="", dims=("component", "xy", "frequency"),
                         description="Fixed one-to-one random mapping of the cas-basis index onto the frequencies")
        h5io.add_dataset(f, "sigma", samples.sigma, units="m", dims=("component", "frequency"),
                         description="Amplitudes sigma_k = sqrt(S(f_k) df) of the series per component")
        if samples.has_parameters:
            write_parameters(f, samples)
        if samples.measured is not None:
            h5io.add_dataset(f, "measured", samples.measured, units="m", dims=("measured_row", "measured_sample"),
                             description="Measured irregularity: row 0 mileage, rows 1-4 the four components")
    return path


def write_parameters(f, samples: SampleSet) -> None:
    """The ``parameter*`` datasets of a sample set with uncertain parameters (samples.h5 and
    histories.h5 alike)."""
    h5io.add_dimension(f, "parameter", np.array(samples.parameter_names, dtype=h5io.STRING_DTYPE), units="",
                       description="Uncertain parameters, by their scenario path")
    h5io.add_dataset(f, "parameter_units", np.array(samples.parameter_units, dtype=h5io.STRING_DTYPE), units="",
                     dims=("parameter",), description="SI unit of each uncertain parameter")
    h5io.add_dataset(f, "parameter_value", samples.parameter_value, units="see parameter_units",
                     dims=("point", "parameter"), description="Value of each uncertain parameter at each point (SI)")
    h5io.add_dataset(f, "parameter_z", samples.parameter_z, units="", dims=("point", "parameter"),
                     description="Standard normal coordinates z = L Phi^-1(u) of the parameters (Nataf model)")


def read_parameters(f) -> dict:
    """The SampleSet fields of the ``parameter*`` datasets of an open file ({} when there are none)."""
    if "parameter" not in f:
        return {}
    return dict(parameter_names=tuple(str(v) for v in f["parameter"].asstr()[()]),
                parameter_units=tuple(str(v) for v in f["parameter_units"].asstr()[()]),
                parameter_value=f["parameter_value"][()].astype(np.float64),
                parameter_z=f["parameter_z"][()].astype(np.float64))


def read_samples(path: str | Path) -> SampleSet:
    """Read a samples file back (refuses files of another kind, incomplete or corrupt files)."""
    with h5io.open_input(path, kind="samples") as f:
        try:
            yaml_text = h5io.read_scenario_yaml(f)
            if h5io.sha256_text(yaml_text) != str(f.attrs["scenario_sha256"]):
                raise StoreError(f"{path}: damaged samples file (scenario_yaml does not match its stored "
                                 "SHA-256: edited or corrupt)")
            scenario = scenario_from_text(yaml_text, source=f"{path}:/scenario_yaml")
            return SampleSet(
                scenario=scenario,
                scenario_yaml=yaml_text,
                method=str(f.attrs["sampling_method"]),
                synthesis=str(f.attrs["synthesis"]),
                seed=int(f.attrs["seed"]),
                theta=f["theta"][()],
                probability=f["probability"][()],
                mapping=f["mapping"][()],
                frequency=f["frequency"][()],
                sigma=f["sigma"][()],
                probability_rel_error=float(f.attrs["probability_rel_error"]),
                sha256=str(f.attrs["scenario_sha256"]),
                measured=f["measured"][()] if "measured" in f else None,
                **read_parameters(f),
            )
        except (KeyError, OSError, RuntimeError, ValueError) as exc:
            raise StoreError(f"{path}: damaged samples file ({exc})") from None


def export_irregularity_csv(samples: SampleSet, k: int, path: str | Path | None, *,
                            start: float = 0.0, stop: float | None = None, spacing: float | None = None) -> str:
    """CSV of sample ``k``'s four components and rail-level inputs over [start, stop] [m] (mm values)."""
    from vtsafety.irregularity.synthesis import rail_inputs

    cfg = samples.scenario.irregularity
    spacing = spacing or cfg.spacing
    stop = samples.scenario.run_length() if stop is None else stop
    if stop <= start:
        raise StoreError(f"empty mileage range {start}..{stop} m")
    x = np.arange(start, stop + 0.5 * spacing, spacing)
    irr = samples.irregularity(k, x)
    rails = rail_inputs(irr)
    header = ("mileage_m,vertical_mm,alignment_mm,cross_level_mm,gauge_mm,"
              "left_vertical_mm,right_vertical_mm,left_lateral_mm,right_lateral_mm")
    table = np.column_stack([x, irr.T * 1e3, rails.T * 1e3])
    lines = [f"# vtsafety sample {k} ({samples.method}, {samples.synthesis}); track frame: y left, z up",
             header]
    lines += [",".join(f"{v:.6g}" for v in row) for row in table]
    text = "\n".join(lines) + "\n"
    if path is not None:
        Path(path).write_text(text)
    return text


__all__ = ["COMPONENTS", "SampleSet", "VARIABLES", "create_sample_set", "export_irregularity_csv",
           "read_samples", "with_parameters", "write_samples"]
