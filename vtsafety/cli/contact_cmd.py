"""``vts contact``: contact-geometry characterisation of a wheel/rail pair."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Annotated, Optional

import typer

from vtsafety.cli._common import err_console, handle_errors


def _cant(text: str) -> float:
    from vtsafety.contact.profiles import parse_ratio
    from vtsafety.errors import ConfigError

    try:
        return parse_ratio(text)
    except ConfigError:
        raise ConfigError(f"--cant: cannot read {text!r} (use e.g. 1/40, 0.025 or 0)") from None


def _points(text: str) -> bool:
    from vtsafety.errors import ConfigError

    if text not in ("single", "multi"):
        raise ConfigError(f"--points must be single or multi, not {text!r}")
    return text == "multi"


def _flank(text: str) -> bool:
    from vtsafety.errors import ConfigError

    if text not in ("conformal", "hertz"):
        raise ConfigError(f"--flank must be conformal or hertz, not {text!r}")
    return text == "conformal"


@handle_errors
def contact(
    wheel: Annotated[Optional[str], typer.Option("--wheel", help="Wheel profile: S1002, cone:1/40 or a file (.csv, .prw) [default: scenario or S1002].")] = None,
    rail: Annotated[Optional[str], typer.Option("--rail", help="Rail profile: CHN60, 60E1 or a file (.csv, .prr) [default: scenario or CHN60].")] = None,
    scenario: Annotated[Optional[Path], typer.Option("--scenario", help="Scenario YAML: contact and wheel settings are read from it; explicit options override.")] = None,
    gauge: Annotated[Optional[float], typer.Option("--gauge", help="Track gauge [mm] (default 1435).")] = None,
    gauge_depth: Annotated[Optional[float], typer.Option("--gauge-depth", help="Depth below the rail top where the gauge is measured [mm] (default 16).")] = None,
    back_to_back: Annotated[Optional[float], typer.Option("--back-to-back", help="Wheelset flange-back distance [mm] (default 1360).")] = None,
    flange_back: Annotated[float, typer.Option("--flange-back", help="Lateral position of the flange back in the wheel profile's coordinates, tape circle = 0, field side + [mm].")] = -70.0,
    r0: Annotated[Optional[float], typer.Option("--r0", help="Nominal rolling radius [mm] (default 430).")] = None,
    cant: Annotated[Optional[str], typer.Option("--cant", help="Rail cant as a slope: 1/40, 1/20, 0 (0 for an already canted profile file).")] = None,
    axle_load: Annotated[Optional[float], typer.Option("--axle-load", help="Axle load for the Hertz ellipse and normal forces [kN] (default: scenario weight share or 140).")] = None,
    friction: Annotated[Optional[float], typer.Option("--friction", help="Friction coefficient [-].")] = None,
    points: Annotated[Optional[str], typer.Option("--points", help="Contact points per wheel: multi (every separate valley of the gap) or single (the deepest) [default: scenario or multi].")] = None,
    flank: Annotated[Optional[str], typer.Option("--flank", help="Normal contact on the flange root and flank: conformal (a patch over the point's interpenetration region) or hertz (one ellipse at the deepest point) [default: scenario or conformal].")] = None,
    y_max: Annotated[float, typer.Option("--y-max", help="Largest lateral displacement of the sweep [mm].", min=0.1, max=30.0)] = 10.0,
    step: Annotated[float, typer.Option("--step", help="Step of the sweep [mm].", min=0.01, max=5.0)] = 0.5,
    amplitude: Annotated[float, typer.Option("--amplitude", help="Amplitude for the equivalent conicity [mm].", min=0.1, max=15.0)] = 3.0,
    yaw: Annotated[float, typer.Option("--yaw", help="Wheelset yaw angle for the loaded solve [mrad] (the conicity is at zero yaw).", min=-50.0, max=50.0)] = 0.0,
    csv_path: Annotated[Optional[Path], typer.Option("--csv", help="Write the table as CSV (units in the header).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON on stdout.")] = False,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="Plot delta r and the contact positions (PNG or SVG).")] = None,
) -> None:
    """Characterise a wheel/rail pair: contact positions, rolling radii, contact angles, Hertz
    ellipse, creep coefficients versus lateral displacement, and the equivalent conicity."""
    import numpy as np

    from vtsafety.contact import ContactParams, build_contact_model
    from vtsafety.contact.characterise import characterise
    from vtsafety.errors import ConfigError

    from vtsafety.config.scenario import Contact

    pair = Contact.model_fields  # the scenario's default pairing
    settings = {
        "wheel": pair["wheel_profile"].default, "rail": pair["rail_profile"].default, "gauge": 1.435,
        "gauge_depth": 0.016, "back_to_back": pair["flange_back_distance"].default, "r0": 0.43,
        "cant": 1.0 / 40.0, "axle_load": 140e3, "friction": 0.3,
        "young_modulus": 2.059e11, "poisson": 0.3, "normal_model": 0, "creep_model": 0,
        "multi_point": pair["points"].default == "multi", "conformal": pair["flank"].default == "conformal",
    }
    if scenario is not None:
        from vtsafety.config import load_scenario
        from vtsafety.contact import CREEP_MODELS, NORMAL_MODELS

        sc = load_scenario(scenario)
        c = sc.contact
        settings.update(
            wheel=c.wheel_profile, rail=c.rail_profile, gauge=c.track_gauge,
            gauge_depth=c.gauge_measuring_depth, back_to_back=c.flange_back_distance,
            cant=c.rail_cant, friction=c.friction, young_modulus=c.youngs_modulus,
            poisson=c.poisson_ratio, normal_model=NORMAL_MODELS[c.normal_model],
            creep_model=CREEP_MODELS[c.creep_model], multi_point=c.points == "multi",
            conformal=c.flank == "conformal", r0=sc.vehicle.geometry.wheel_radius,
        )
        load = getattr(sc, "static_axle_load", None)
        if callable(load):
            settings["axle_load"] = float(load())
    overrides = {
        "wheel": wheel, "rail": rail,
        "gauge": None if gauge is None else gauge * 1e-3,
        "gauge_depth": None if gauge_depth is None else gauge_depth * 1e-3,
        "back_to_back": None if back_to_back is None else back_to_back * 1e-3,
        "r0": None if r0 is None else r0 * 1e-3,
        "cant": None if cant is None else _cant(cant),
        "axle_load": None if axle_load is None else axle_load * 1e3,
        "friction": friction,
        "multi_point": None if points is None else _points(points),
        "conformal": None if flank is None else _flank(flank),
    }
    settings.update({k: v for k, v in overrides.items() if v is not None})
    if not settings["axle_load"] > 0:
        raise ConfigError("--axle-load must be > 0")
    params = ContactParams(
        friction=settings["friction"], young_modulus=settings["young_modulus"], poisson=settings["poisson"],
        rolling_radius=settings["r0"], rail_cant=settings["cant"], track_gauge=settings["gauge"],
        gauge_depth=settings["gauge_depth"], back_to_back=settings["back_to_back"],
        flange_back_position=flange_back * 1e-3, normal_model=settings["normal_model"],
        creep_model=settings["creep_model"], multi_point=settings["multi_point"],
        conformal=settings["conformal"],
    )
    err_console.print("building the contact model (first run compiles, ~1 min) ...", markup=False)
    cm = build_contact_model(settings["wheel"], settings["rail"], params)
    n = int(round(y_max / step))
    shifts = np.linspace(-n * step, n * step, 2 * n + 1) * 1e-3
    result = characterise(cm, shifts, axle_load=settings["axle_load"], amplitude=amplitude * 1e-3, yaw=yaw * 1e-3)
    names = [f"{name}_{unit.replace(' ', '').replace('^', '')}" for name, unit, _ in result.columns]
    info = {
        "wheel": str(settings["wheel"]), "rail": str(settings["rail"]),
        "track_gauge_m": settings["gauge"], "gauge_depth_m": settings["gauge_depth"],
        "back_to_back_m": settings["back_to_back"], "flange_back_position_m": flange_back * 1e-3,
        "contact_half_distance_m": cm.b, "rail_head_lateral_position_m": cm.rail_y0,
        "rolling_radius_m": settings["r0"], "rail_cant": settings["cant"],
        "axle_load_N": settings["axle_load"], "friction": settings["friction"],
        "points": "multi" if settings["multi_point"] else "single",
        "flank": "conformal" if settings["conformal"] else "hertz",
        "equivalent_conicity": result.conicity, "conicity_amplitude_m": result.amplitude,
        "conicity_method": "kinematic wavelength (UIC 519 definition): 4 pi^2 r0 b / L^2",
        "yaw_rad": yaw * 1e-3,
        "unconverged_rows": int((~result.converged).sum()),
        "status_codes": "0 ok, 1 wheel lift (a wheel off its rail), 2 contact at a profile edge or outside the "
                        "table, 8 loaded force balance not met (values NaN, not a result)",
    }
    if csv_path is not None:
        with open(csv_path, "w", newline="") as fh:
            fh.write("".join(f"# {k}: {v}\n" for k, v in info.items()))
            w = csv.writer(fh)
            w.writerow(names + ["status", "converged"])
            for row, st, ok in zip(result.rows, result.status, result.converged):
                w.writerow([f"{v:.6g}" for v in row] + [int(st), int(ok)])
        err_console.print(f"wrote {csv_path}", markup=False)
    if plot is not None:
        _plot(result, plot, info)
        err_console.print(f"wrote {plot}", markup=False)
    if as_json:
        finite = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in info.items()}
        doc = {
            **finite,
            "columns": [{"name": nm, "unit": u, "description": d} for nm, u, d in result.columns],
            "rows": [[None if not math.isfinite(v) else float(v) for v in row] for row in result.rows],
            "status": [int(s) for s in result.status],
            "converged": [bool(c) for c in result.converged],
        }
        typer.echo(json.dumps(doc, allow_nan=False))
        return
    _table(result, info)


def _table(result, info) -> None:
    from rich.console import Console
    from rich.table import Table

    cols = ["y", "roll", "yw_left", "yw_right", "yr_left", "yr_right", "delta_r", "angle_left",
            "angle_right", "a_left", "b_left", "N_left", "N_right", "f11_left", "f22_left"]
    idx = {name: i for i, (name, _, _) in enumerate(result.columns)}
    units = {name: unit for name, unit, _ in result.columns}
    table = Table(title=f"{info['wheel']} on {info['rail']}: equivalent conicity "
                        f"{info['equivalent_conicity']:.4f} at {info['conicity_amplitude_m'] * 1e3:.1f} mm")
    for c in cols:
        table.add_column(f"{c.replace('_left', ' L').replace('_right', ' R')}\n[{units[c]}]", justify="right", no_wrap=True)
    for row, st, ok in zip(result.rows, result.status, result.converged):
        cells = [f"{row[idx[c]]:.2f}" if ok or c == "y" else "-" for c in cols]
        if not ok:
            cells[0] += " !"
        elif st:
            cells[0] += "*"
        table.add_row(*cells)
    import sys

    Console(width=None if sys.stdout.isatty() else 200).print(table)
    if (result.status[result.converged] != 0).any():
        err_console.print("* contact at a profile edge or wheel lift (status != 0)", markup=False)
    if not result.converged.all():
        bad = result.rows[~result.converged, idx["y"]]
        err_console.print(f"! loaded force balance not met at y = {', '.join(f'{v:g}' for v in bad)} mm "
                          "(no result there; status 8)", markup=False)


def _plot(result, path: Path, info) -> None:
    import numpy as np

    from vtsafety.errors import ConfigError

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise ConfigError("--plot needs matplotlib (pip install vtsafety[plot])") from None
    idx = {name: i for i, (name, _, _) in enumerate(result.columns)}
    y = result.rows[:, idx["y"]]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    ax1.plot(y, result.rows[:, idx["delta_r"]], "k.-", ms=3)
    ax1.set_ylabel("Δr = r_L − r_R [mm]")
    ax1.set_title(f"{info['wheel']} / {info['rail']}, λe = {info['equivalent_conicity']:.3f}")
    ax1.grid(True, alpha=0.3)
    for name, style in (("yw_left", "b.-"), ("yw_right", "r.-")):
        ax2.plot(y, result.rows[:, idx[name]], style, ms=3, label=name.replace("yw_", "wheel "))
    # multi-point contact: the stronger further point of each wheel, where one carries load
    for side, colour in (("left", "b"), ("right", "r")):
        yw2 = np.where(result.rows[:, idx[f"N2_{side}"]] > 0.0, result.rows[:, idx[f"yw2_{side}"]], np.nan)
        if np.isfinite(yw2).any():
            ax2.plot(y, yw2, "o", mfc="none", mec=colour, ms=3, label=f"wheel {side}, second point")
    ax2.set_ylabel("contact position on wheel [mm]")
    ax2.set_xlabel("lateral displacement y [mm]")
    for ax in (ax1, ax2):  # shifts without a loaded force balance: no result, marked
        for yb in y[~result.converged]:
            ax.axvspan(yb - 0.25, yb + 0.25, color="tab:red", alpha=0.15, lw=0)
    if not result.converged.all():
        ax2.plot([], [], color="tab:red", alpha=0.3, lw=6, label="force balance not met (no result)")
    ax2.legend()
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    suffix = path.suffix.lower()
    if suffix not in (".png", ".svg", ".pdf"):
        raise ConfigError(f"--plot: use a .png or .svg file name, got {path.name!r}")
    fig.savefig(path)
    plt.close(fig)
