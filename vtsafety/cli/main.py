"""The ``vts`` command: one Typer app, one module per subcommand."""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from vtsafety import __version__

app = typer.Typer(
    name="vts",
    help=(
        "Probabilistic running-safety evaluation of a high-speed train on slab track: "
        "sample -> simulate -> evolve -> report."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # help texts are plain text: their units in brackets ("[mm]", "[km/h]") are not rich markup
    rich_markup_mode=None,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"vtsafety {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[
        Optional[bool],
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit."),
    ] = None,
) -> None:
    """vtsafety command-line interface."""


def _register() -> None:
    # One module per subcommand; they import numerical code lazily, inside the command, so that
    # `vts --help`, `--version` and `vts config` never import numba.
    from vtsafety.cli import (
        config_cmd,
        contact_cmd,
        evolve_cmd,
        plot_cmd,
        report_cmd,
        run_cmd,
        sample_cmd,
        simulate_cmd,
    )

    app.add_typer(config_cmd.app, name="config")
    app.command("sample")(sample_cmd.sample)
    app.command("sample-show")(sample_cmd.sample_show)
    app.command("simulate")(simulate_cmd.simulate)
    app.command("evolve")(evolve_cmd.evolve)
    app.command("report")(report_cmd.report)
    app.command("run")(run_cmd.run)
    app.command("contact")(contact_cmd.contact)
    app.command("plot")(plot_cmd.plot)


_register()


def main() -> None:  # pragma: no cover - console-script shim
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
