"""``vts config``: validate, show (fully resolved) and the JSON Schema of scenarios."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from vtsafety.cli._common import handle_errors, print_error, print_warning

app = typer.Typer(help="Validate and inspect scenario files.", no_args_is_help=True, rich_markup_mode=None)


@app.command("validate")
@handle_errors
def validate(
    files: Annotated[list[Path], typer.Argument(help="Scenario YAML file(s) to validate.")],
) -> None:
    """Validate scenario files; print one located line per problem, exit 2 if any is invalid.

    Valid but questionable settings (e.g. an output spacing too coarse for the evaluation
    bandwidth) are printed as warnings on stderr and do not change the exit code.
    """
    from vtsafety.config import load_scenario
    from vtsafety.errors import ConfigError

    bad = 0
    for path in files:
        try:
            scenario = load_scenario(path)
        except ConfigError as exc:
            bad += 1
            print_error(str(exc))
            continue
        for warning in scenario.warnings():
            print_warning(f"{path}: {warning}")
        speeds = ", ".join(f"{v * 3.6:.0f}" for v in scenario.operation.speeds)
        unc = f"; {len(scenario.uncertain.parameters)} uncertain parameter(s)" if scenario.uncertain is not None else ""
        typer.echo(f"{path}: ok ({scenario.name}; {scenario.sampling.method} x {scenario.sampling.points}; {speeds} km/h{unc})")
    if bad:
        raise typer.Exit(2)


@app.command("show")
@handle_errors
def show(
    file: Annotated[Path, typer.Argument(help="Scenario YAML file.")],
) -> None:
    """Print the fully resolved scenario (every default filled in, SI units) as YAML."""
    from vtsafety.config import load_scenario, scenario_to_yaml

    typer.echo(scenario_to_yaml(load_scenario(file)), nl=False)


@app.command("schema")
@handle_errors
def schema() -> None:
    """Print the JSON Schema of scenario files."""
    from vtsafety.config import scenario_schema_json

    typer.echo(scenario_schema_json())
