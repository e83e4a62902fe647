"""The contact's kernels compile once per wheel side, not twice.

numba types a constant argument of a call inside jitted code as a literal and compiles the callee
once per value: ``_one_wheel(cm, 1, ...)`` beside ``_one_wheel(cm, -1, ...)`` compiled the whole
contact (the table readers, the online search, the contact point) twice, about 30 s of the first
coupled run from an empty cache, and the step was no faster for it (BENCHMARKS.md, speed section).
So jitted code passes the wheel side as a value computed at run time.  This checks the source: no
call inside an ``@njit`` function passes a numeric constant (or its negation) as the ``side``
argument of a jitted contact function that takes one.  Calls from plain Python are not literals
(numba types a Python int as int64) and are not checked.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "vtsafety"


def _is_njit(node: ast.FunctionDef) -> bool:
    for d in node.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        if isinstance(target, ast.Name) and target.id == "njit":
            return True
    return False


def _constant(node: ast.AST) -> bool:
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        node = node.operand
    return isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool)


def _jitted_functions():
    """(module path, FunctionDef) of every @njit function in the package."""
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and _is_njit(node):
                yield path, node


def test_no_jitted_call_passes_a_constant_wheel_side():
    # the jitted functions with a parameter named 'side', and its position
    side_position = {}
    for _, fn in _jitted_functions():
        names = [a.arg for a in fn.args.args]
        if "side" in names:
            side_position[fn.name] = names.index("side")
    assert {"_one_wheel", "table_points", "online_points", "_locate", "slot_from_corners"} <= set(side_position)
    offenders = []
    for path, fn in _jitted_functions():
        for call in ast.walk(fn):
            if not isinstance(call, ast.Call) or not isinstance(call.func, ast.Name):
                continue
            pos = side_position.get(call.func.id)
            if pos is None or pos >= len(call.args):
                continue
            if _constant(call.args[pos]):
                offenders.append(f"{path.relative_to(PACKAGE.parent)}:{call.lineno} {fn.name} -> {call.func.id}")
    assert not offenders, "a constant wheel side compiles the callee once per side: " + ", ".join(offenders)


def _int_constant(node: ast.AST) -> bool:
    """An integer constant (or its negation): numba types it as a literal; a float constant it
    does not (so float constants compile once)."""
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        node = node.operand
    return isinstance(node, ast.Constant) and isinstance(node.value, int) and not isinstance(node.value, bool)


def _is_inlined(node: ast.FunctionDef) -> bool:
    return any(isinstance(d, ast.Call) and any(k.arg == "inline" for k in d.keywords) for d in node.decorator_list)


def test_no_jitted_call_passes_an_integer_constant_to_a_contact_kernel():
    # The same for any integer argument of a compiled (not inlined) function of the contact model
    # (first parameter cm): _point(..., 0, ...) for the deepest point beside _point(..., o, ...)
    # for the further ones compiled the contact point twice (about 2 s of a first run).
    params = {fn.name: [a.arg for a in fn.args.args] for _, fn in _jitted_functions()
              if not _is_inlined(fn) and fn.args.args and fn.args.args[0].arg == "cm"}
    assert {"_point", "_one_wheel", "slot_from_corners", "flank_patch"} <= set(params)
    offenders = []
    for path, fn in _jitted_functions():
        for call in ast.walk(fn):
            if isinstance(call, ast.Call) and isinstance(call.func, ast.Name) and call.func.id in params:
                for i, arg in enumerate(call.args):
                    if _int_constant(arg):
                        name = params[call.func.id][i] if i < len(params[call.func.id]) else str(i)
                        offenders.append(f"{path.relative_to(PACKAGE.parent)}:{call.lineno} {fn.name} -> "
                                         f"{call.func.id}({name}={ast.unparse(arg)})")
    assert not offenders, "an integer constant compiles the callee once per value: " + ", ".join(offenders)


def test_the_check_sees_a_constant_side():
    # the check itself: a literal side in a jitted caller is found, a computed one is not
    src = (
        "@njit\n"
        "def f(cm):\n"
        "    a = g(cm, -1, 0.0)\n"
        "    for w in range(2):\n"
        "        b = g(cm, 1 - 2 * w, 0.0)\n"
    )
    fn = ast.parse(src).body[0]
    calls = [c for c in ast.walk(fn) if isinstance(c, ast.Call) and getattr(c.func, "id", "") == "g"]
    assert [_constant(c.args[1]) for c in calls] == [True, False]
    assert [_int_constant(c.args[1]) for c in calls] == [True, False]
    assert not _int_constant(calls[0].args[2])  # 0.0: numba types floats without literals
