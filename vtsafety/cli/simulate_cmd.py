"""``vts simulate``: run the coupled model for every point and speed of a samples file."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer

from vtsafety.cli._common import EXIT_FAILED_SAMPLES, err_console, handle_errors


@handle_errors
def simulate(
    samples_file: Annotated[Optional[Path], typer.Argument(help="Samples file (HDF5) from `vts sample` (not with --deterministic).")] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="Histories file to write (HDF5).")] = Path("histories.h5"),
    deterministic: Annotated[bool, typer.Option("--deterministic", help="One run of --scenario: its measured irregularity file, or one random-phase realisation from its seed; every channel stored.")] = False,
    scenario: Annotated[Optional[Path], typer.Option("--scenario", help="Scenario YAML for --deterministic.")] = None,
    csv: Annotated[Optional[Path], typer.Option("--csv", help="With --deterministic: also write the channels as CSV.")] = None,
    jobs: Annotated[int, typer.Option("--jobs", "-j", min=0, help="Worker processes; 0 = all available cores.")] = 1,
    resume: Annotated[bool, typer.Option("--resume", help="Continue an unfinished output; finished samples are kept.")] = False,
    retry_failed: Annotated[bool, typer.Option("--retry-failed", help="With --resume, rerun the samples recorded as failed.")] = False,
    force: Annotated[bool, typer.Option("--force", help="Start again over an existing output (replaced only when done).")] = False,
    speeds: Annotated[Optional[list[float]], typer.Option("--speeds", help="Run only these scenario speeds [km/h] (repeatable).")] = None,
    only: Annotated[Optional[str], typer.Option("--only", help="Run only these points: K, A..B or a comma list.")] = None,
    backend: Annotated[str, typer.Option("--backend", help="loky (local processes), dask or ray.")] = "loky",
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", help="Cluster address: dask scheduler (tcp://host:8786) or ray (auto, ray://host:10001); none: a local cluster of --jobs workers.")] = None,
    allow_failed: Annotated[bool, typer.Option("--allow-failed", help="Exit 0 even when some samples failed.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress output.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON summary on stdout.")] = False,
) -> None:
    """Synthesise the irregularities, run the vehicle-track model and store the index histories.

    Exit codes: 0 all samples ok, 2 bad input, 3 finished with failed samples (unless --allow-failed).
    """
    import joblib

    from vtsafety.cli.progress import progress_reporter
    from vtsafety.errors import ConfigError
    from vtsafety.simulate import VehicleTrackRunner, export_histories_csv, simulate_file

    if jobs == 0:
        jobs = joblib.cpu_count()
    runner = None
    source = samples_file
    if deterministic:
        from vtsafety.config import load_scenario
        from vtsafety.samples import create_deterministic_set

        if scenario is None or samples_file is not None:
            raise ConfigError("--deterministic takes --scenario FILE and no samples file")
        if only or retry_failed:
            raise ConfigError("--only and --retry-failed do not apply to --deterministic")
        sc = load_scenario(scenario)
        if sc.uncertain is not None:
            err_console.print(f"note: a deterministic run holds the {len(sc.uncertain.parameters)} uncertain "
                              "parameter(s) at the scenario's own values", markup=False, highlight=False)
        source = create_deterministic_set(sc)
        runner = VehicleTrackRunner(all_channels=True)
    else:
        if samples_file is None:
            raise ConfigError("give a samples file (or --deterministic --scenario FILE)")
        if scenario is not None or csv is not None:
            raise ConfigError("--scenario and --csv go with --deterministic")
    if csv is not None and csv.exists() and not force:
        raise ConfigError(f"{csv}: output exists; pass --force to overwrite it")
    with progress_reporter("simulate", quiet=quiet) as progress:
        summary = simulate_file(
            source, output, jobs=jobs, resume=resume, force=force, speeds_kmh=speeds, only=only,
            retry_failed=retry_failed, backend=backend, scheduler=scheduler, progress=progress, runner=runner,
            log=None if quiet else (lambda msg: err_console.print(msg, markup=False, highlight=False)),
        )
    if csv is not None and summary.ok:
        export_histories_csv(summary.output, csv, force=force)
    for speed, k, reason in summary.failures[:20]:
        err_console.print(f"failed: speed {speed * 3.6:g} km/h, point {k}: {reason}", markup=False, highlight=False)
    if len(summary.failures) > 20:
        err_console.print(f"... and {len(summary.failures) - 20} more failed samples", markup=False)
    not_run = summary.total - summary.ok - summary.failed
    if as_json:
        typer.echo(json.dumps({
            "output": str(summary.output), "samples": summary.total, "ok": summary.ok, "failed": summary.failed,
            "not_run": not_run, "ran": summary.ran, "skipped": summary.skipped, "seconds": round(summary.seconds, 3),
        }))
    else:
        err_console.print(
            f"{summary.ok} ok, {summary.failed} failed, {not_run} not run of {summary.total} samples "
            f"({summary.ran} run now, {summary.skipped} kept) in {summary.seconds:.1f} s",
            markup=False, highlight=False,
        )
        typer.echo(str(summary.output))
    if summary.failed and not allow_failed:
        raise typer.Exit(EXIT_FAILED_SAMPLES)
