"""The import layering: the numerical core never imports the scenario, file or command layers.

The core packages (vehicle, track, contact, irregularity, line, dynamics, and the PDEM solver) take
plain arrays and typed model objects; reading scenarios (``vtsafety.config``), files
(``vtsafety.io``), the pipeline steps and the command line sit above them.  The one exception is
``pdem/store.py``, which is the PDEM's file layer (it reads histories.h5 and writes evolution.h5).
Every import statement is checked, including those inside functions.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "vtsafety"
CORE = ("vehicle", "track", "contact", "irregularity", "line", "dynamics", "pdem",
        "integrators.py", "indices.py", "uncertain.py", "errors.py", "_jit.py")
UPPER = ("vtsafety.config", "vtsafety.io", "vtsafety.cli", "vtsafety.report", "vtsafety.simulate",
         "vtsafety.study", "vtsafety.samples", "vtsafety.run", "vtsafety.runner", "vtsafety.api")
FILE_LAYERS = {"pdem/store.py"}


def _imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.lineno, node.module))
    return found


@pytest.mark.parametrize("package", CORE)
def test_the_core_never_imports_the_layers_above_it(package):
    bad = []
    root = PACKAGE / package
    for path in [root] if root.is_file() else sorted(root.rglob("*.py")):
        rel = str(path.relative_to(PACKAGE))
        if rel in FILE_LAYERS:
            continue
        for line, module in _imports(path):
            if any(module == up or module.startswith(up + ".") for up in UPPER):
                bad.append(f"{rel}:{line} imports {module}")
    assert not bad, "core modules import upper layers:\n" + "\n".join(bad)


def test_the_check_sees_imports_inside_functions(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from vtsafety.io.hdf5 import open_input\n")
    assert (2, "vtsafety.io.hdf5") in _imports(probe)
