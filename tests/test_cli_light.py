"""`vts --version`, `--help` and config validation stay light: they never import numba."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "paper-350kmh.yaml"

SNIPPET = """
import sys
from typer.testing import CliRunner
from vtsafety.cli.main import app
runner = CliRunner()
for argv in (["--version"], ["--help"], ["config", "validate", {config!r}], ["config", "show", {config!r}],
             ["simulate", "--help"], ["evolve", "--help"], ["report", "--help"], ["contact", "--help"]):
    result = runner.invoke(app, argv)
    assert result.exit_code == 0, (argv, result.output)
print("numba" in sys.modules, "h5py" in sys.modules)
"""


def test_help_version_and_validation_import_no_numba():
    proc = subprocess.run([sys.executable, "-c", SNIPPET.format(config=str(CONFIG))],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["False", "False"], proc.stdout

