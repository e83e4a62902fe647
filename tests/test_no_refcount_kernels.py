"""The kernels compiled without reference counting (``njit(refcount=False)``, numba's private
``_nrt`` switch) keep to the rules that make that safe.

Without reference counting numba neither counts nor frees arrays. A kernel compiled that way is
correct only if it never allocates an array (it would leak, or be freed while in use) and never
returns one (a returned view is never counted: the caller may free its base). Two silent failure
modes are checked here:

* a no-refcount kernel that allocates (``np.empty``, ``.copy()``, ...) or returns an array;
* a plain ``@njit`` helper that allocates and is called from a no-refcount kernel: numba compiles
  a callee with its first caller's flags, so the helper inherits reference counting off when that
  kernel is compiled first, and its allocations are then never counted.

The first is checked on the source (allocating calls) and on the compiled code (the return type
of every compiled signature, after a coupled run has compiled them); the second on the source's
call graph.  numba itself is pinned in pyproject.toml to the range these checks ran on.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "vtsafety"

#: numpy functions that return a new array
ALLOCATING = {
    "empty", "zeros", "ones", "full", "array", "asarray", "ascontiguousarray", "empty_like", "zeros_like",
    "ones_like", "full_like", "copy", "concatenate", "stack", "hstack", "vstack", "append", "arange",
    "linspace", "dot", "outer", "sort", "argsort", "unique", "cumsum", "diff", "interp", "searchsorted",
    "where", "maximum", "minimum", "abs", "sqrt", "exp", "sin", "cos", "clip", "transpose", "reshape",
}  # fmt: skip
#: array methods that return a new array
ALLOCATING_METHODS = {"copy", "astype", "reshape", "flatten", "ravel", "transpose", "cumsum"}


def _decorator_kind(node: ast.FunctionDef) -> str | None:
    """'none' for @njit(refcount=False), 'counted' for any other @njit, None otherwise."""
    for d in node.decorator_list:
        call = d if isinstance(d, ast.Call) else None
        target = call.func if call else d
        if isinstance(target, ast.Name) and target.id == "njit":
            if call and any(k.arg == "refcount" and isinstance(k.value, ast.Constant) and k.value.value is False
                            for k in call.keywords):
                return "none"
            return "counted"
    return None


def _allocations(node: ast.FunctionDef, np_names: set[str]) -> list[str]:
    """Allocating calls in a function's body: ``np.zeros(...)``, ``x.copy()``..."""
    found = []
    for sub in ast.walk(node):
        if not isinstance(sub, ast.Call) or not isinstance(sub.func, ast.Attribute):
            continue
        base, attr = sub.func.value, sub.func.attr
        if isinstance(base, ast.Name) and base.id in np_names:
            if attr in ALLOCATING and not (attr in ("maximum", "minimum", "abs", "sqrt", "exp", "sin", "cos", "clip")
                                           and _scalar_args(sub)):
                found.append(f"line {sub.lineno}: {base.id}.{attr}()")
        elif attr in ALLOCATING_METHODS and not (isinstance(base, ast.Name) and base.id == "math"):
            found.append(f"line {sub.lineno}: .{attr}()")
    return found


def _scalar_args(call: ast.Call) -> bool:
    """A ufunc applied to what the source shows to be scalars (constants, names of scalars are not
    knowable: treated as arrays unless every argument is a constant or an element access)."""
    return all(isinstance(a, (ast.Constant, ast.Subscript, ast.BinOp, ast.UnaryOp)) for a in call.args)


def _modules():
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        out[".".join(rel.parts)] = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    return out


def _kernels():
    """{(module, name): (kind, node, module's numpy names, module's imported names)}."""
    table, imports = {}, {}
    for mod, tree in _modules().items():
        np_names = {a.asname or a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names
                    if a.name == "numpy"}  # fmt: skip
        names = {}
        for n in tree.body:
            if isinstance(n, ast.ImportFrom) and n.module and n.module.startswith("vtsafety"):
                for a in n.names:
                    names[a.asname or a.name] = (n.module, a.name)
        imports[mod] = names
        for n in tree.body:
            if isinstance(n, ast.FunctionDef):
                kind = _decorator_kind(n)
                if kind is not None:
                    table[(mod, n.name)] = (kind, n, np_names)
    return table, imports


TABLE, IMPORTS = _kernels()
NO_REFCOUNT = sorted(k for k, v in TABLE.items() if v[0] == "none")


def test_the_source_check_sees_the_kernels():
    # the step kernels of every model part: if this drops, the decorator spelling changed and the
    # checks below would pass vacuously
    assert len(NO_REFCOUNT) >= 60
    mods = {m for m, _ in NO_REFCOUNT}
    assert {"vtsafety.dynamics.kernel", "vtsafety.contact.kernel", "vtsafety.track.kernels"} <= mods


def test_the_allocation_check_finds_an_allocation():
    tree = ast.parse("import numpy as np\n@njit(refcount=False)\ndef f(a):\n    b = np.empty(3)\n    c = a.copy()\n"
                     "    return np.sqrt(2.0)\n")
    fn = tree.body[1]
    assert _decorator_kind(fn) == "none"
    assert _allocations(fn, {"np"}) == ["line 4: np.empty()", "line 5: .copy()"]


def _inheriting_callees(key, table, imports) -> list[str]:
    """Plain @njit helpers that allocate and are called from the no-refcount kernel ``key``."""
    mod = key[0]
    out = []
    for sub in ast.walk(table[key][1]):
        if isinstance(sub, ast.Call) and isinstance(sub.func, ast.Name):
            name = sub.func.id
            callee = (mod, name) if (mod, name) in table else imports[mod].get(name)
            if callee in table and table[callee][0] == "counted":
                c_bad = _allocations(table[callee][1], table[callee][2])
                if c_bad:
                    out.append(f"{callee[0]}.{callee[1]} ({c_bad[0]})")
    return out


def test_the_call_graph_check_finds_an_allocating_helper():
    tree = ast.parse("import numpy as np\n@njit\ndef helper(n):\n    return np.zeros(n)\n"
                     "@njit(refcount=False)\ndef kernel(a):\n    helper(3)\n")
    table = {("m", n.name): (_decorator_kind(n), n, {"np"}) for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert _inheriting_callees(("m", "kernel"), table, {"m": {}}) == ["m.helper (line 4: np.zeros())"]


@pytest.mark.parametrize("key", NO_REFCOUNT, ids=[f"{m.rsplit('.', 1)[-1]}.{n}" for m, n in NO_REFCOUNT])
def test_a_no_refcount_kernel_allocates_nothing_and_calls_no_allocating_helper(key):
    kind, node, np_names = TABLE[key]
    bad = _allocations(node, np_names)
    assert not bad, f"{key[0]}.{key[1]} is compiled without reference counting but allocates: {bad}"
    inherit = _inheriting_callees(key, TABLE, IMPORTS)
    assert not inherit, f"{key[1]} (no reference counting) calls allocating helpers that would inherit it: {inherit}"


#: Coupled runs through every contact and track path (the probe of the compiled-code check)
PROBE = r"""
import json, sys
from numba.core import types
from vtsafety._jit import NO_REFCOUNT_KERNELS
from vtsafety.config import scenario_from_text
from vtsafety.runner import VehicleTrackRunner
from vtsafety.samples import create_sample_set

base = ("irregularity: {wavelength_min: 2 m, wavelength_max: 30 m, frequencies: 256}\n"
        "sampling: {points: 2, seed: 3, probability_accuracy: 0.3}\noperation: {speeds: [300 km/h]}\n"
        "solver: {lead_in: 8 m, evaluation_length: 8 m, output_spacing: 0.5 m}\n")
status = []
for extra in ("track: {window_length: 100 m}\n",
              "track: {model: rails}\ncontact: {geometry: online, points: multi}\n",
              "contact: {normal_model: hertz_fit, creep_model: kalker_fit}\ntrack: {model: rigid}\n"
              "line: {curve: {radius: 20000 m, cant: 20 mm, transition: 10 m, length: 50 m, start: 2 m}}\n",
              "contact: {wheel_profile: 'cone:1/40'}\ntrack: {model: rigid}\n"):
    sc = scenario_from_text(base + extra)
    vt = VehicleTrackRunner()
    status.append(int(vt.run(create_sample_set(sc), 0, float(sc.operation.speeds[0]), vt.channels(sc).names)[0]))

def holds_array(t):
    if isinstance(t, types.Array):
        return True
    return isinstance(t, types.BaseTuple) and any(holds_array(x) for x in t.types)

compiled = [(d, sig) for d in NO_REFCOUNT_KERNELS for sig in d.overloads]
bad = [f"{d.py_func.__module__}.{d.py_func.__name__}{sig} -> {d.overloads[sig].signature.return_type}"
       for d, sig in compiled if holds_array(d.overloads[sig].signature.return_type)]
print(json.dumps({"status": status, "kernels": len(NO_REFCOUNT_KERNELS),
                  "compiled": len({id(d) for d, _ in compiled}), "bad": bad}))
"""


@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_no_compiled_no_refcount_kernel_returns_an_array(tmp_path):
    """Every compiled signature of every no-refcount dispatcher returns scalars or nothing.

    Compiled from an empty numba cache in a fresh process (code loaded from the cache does not
    record its callees' signatures): a few minutes, so ``slow``; run it when the numba pin in
    pyproject.toml moves (``python -m pytest -m slow tests/test_no_refcount_kernels.py``).
    """
    import json
    import os
    import subprocess
    import sys

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    done = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=1700)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["status"] == [1, 1, 1, 1]
    # most of the no-refcount kernels ran (a few serve other paths)
    assert result["compiled"] >= 0.6 * result["kernels"], result
    assert not result["bad"], "no-refcount kernels that return arrays:\n" + "\n".join(result["bad"])
