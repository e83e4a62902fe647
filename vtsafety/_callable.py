"""Modules that are also the API functions of the same name.

``vtsafety.simulate`` and ``vtsafety.report`` are modules, and ``vts.simulate(...)`` and
``vts.report(...)`` are steps of the Python API (:mod:`vtsafety.api`).  Once a module is
imported, Python binds its name on the package to the module object, which would shadow the
function.  So these two modules are made callable: calling the module calls the API function.
"""

from __future__ import annotations

import sys
import types


def make_callable(module_name: str, function_name: str) -> None:
    """Let ``sys.modules[module_name](...)`` call ``vtsafety.api.<function_name>(...)``."""

    class _CallableModule(types.ModuleType):
        def __call__(self, *args, **kwargs):
            from vtsafety import api

            return getattr(api, function_name)(*args, **kwargs)

    sys.modules[module_name].__class__ = _CallableModule
