"""Optional dependencies: import one (or fail naming the pip command), or ask if one imports."""

from __future__ import annotations

import functools
import importlib
from types import ModuleType

from .errors import MissingDependencyError

__all__ = ["importable", "require"]


def require(module: str, extra: str, purpose: str) -> ModuleType:
    """Import ``module``, or raise :class:`MissingDependencyError` naming ``fofly[extra]``.

    ``purpose`` completes "... is needed for <purpose>", e.g. ``"plots"``.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        top = module.split(".")[0]
        raise MissingDependencyError(
            f"{top} is needed for {purpose} but is not installed; "
            f"install it with: pip install 'fofly[{extra}]'"
        ) from exc


@functools.cache
def importable(module: str) -> bool:
    """True when ``module`` imports; one that is installed but fails to import (e.g. built
    for another numpy) counts as absent.  Cached: asked once per process."""
    try:
        importlib.import_module(module)
    except ImportError:
        return False
    return True
