"""Optional dependencies: import one, or fail with the pip command that installs it."""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import MissingDependencyError

__all__ = ["require"]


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
