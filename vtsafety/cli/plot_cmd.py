"""``vts plot``: one run's time histories and their spectra (a deterministic run, or one sample
of a study by its point index)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from vtsafety.cli._common import err_console, handle_errors, split_list


@handle_errors
def plot(
    histories_file: Annotated[Path, typer.Argument(help="Histories file (HDF5) from `vts simulate`.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Figure to write: NAME.png (NAME.svg, NAME.csv and NAME.psd.csv beside it).")],
    point: Annotated[int, typer.Option("--point", min=0, help="Sample (point index k) to draw.")] = 0,
    speed: Annotated[Optional[float], typer.Option("--speed", help="Speed to draw [km/h]; default the first of the file.")] = None,
    channels: Annotated[Optional[list[str]], typer.Option("--channels", "-c", help="Channels to draw (comma list or repeated); default the file's safety indices.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite existing figure files.")] = False,
) -> None:
    """Draw one sample's channels along the run and their power spectral densities.

    Each channel gets a panel of its history over the evaluation window (with its limit) and one
    of its Welch PSD against spatial frequency [1/m] (top axis: frequency at the run's speed [Hz]).
    The drawn data go to NAME.csv (histories) and NAME.psd.csv (spectra).  Exit codes: 0 ok,
    2 bad input or option.
    """
    from vtsafety.report.plots import require_matplotlib
    from vtsafety.report.runplot import plot_run

    require_matplotlib()
    files = plot_run(histories_file, output, point=point, speed_kmh=speed, channels=split_list(channels) or None,
                     force=force)
    for f in files:
        typer.echo(str(f))
    err_console.print(f"drew point {point} of {histories_file}", markup=False, highlight=False)
