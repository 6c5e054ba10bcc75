"""Modules imported on first use (keeps ``import continuation`` / ``import shells`` light).

``scipy.sparse`` and its linear algebra cost 0.2-0.4 s to import; a solve needs them, an import
does not.  Use as::

    if TYPE_CHECKING:
        import scipy.sparse as sparse
    else:
        sparse = lazy_module("scipy.sparse")
"""
from __future__ import annotations

import importlib
import types
from typing import Any

__all__ = ["lazy_module"]


class _LazyModule(types.ModuleType):
    """A module proxy that imports the real module on the first attribute access."""

    def __init__(self, name: str):
        super().__init__(name)
        self.__dict__["_lazy_name"] = name
        self.__dict__["_lazy_module"] = None

    def __getattr__(self, attribute: str) -> Any:
        module = self.__dict__["_lazy_module"]
        if module is None:
            module = importlib.import_module(self.__dict__["_lazy_name"])
            self.__dict__["_lazy_module"] = module
        return getattr(module, attribute)


def lazy_module(name: str) -> Any:
    """A proxy for the module ``name`` that imports it on first use."""
    return _LazyModule(name)
