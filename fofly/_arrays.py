"""Array-library helpers shared by every layer (no imports from fofly, torch never imported)."""

from __future__ import annotations

from typing import Any

__all__ = ["is_torch"]


def is_torch(x: Any) -> bool:
    """True for a torch tensor (checked without importing torch)."""
    return type(x).__module__.startswith("torch") and hasattr(x, "detach")
