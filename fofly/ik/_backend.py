"""The few array operations the IK iteration needs, for numpy and for torch (same algorithm).

numpy and torch agree on arithmetic operators, indexing and most elementwise functions; this
module holds the ones they spell differently.  Row bookkeeping (targets, attempts, counters)
stays in numpy; the rows' numbers live in the backend's arrays (on the torch device).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["Backend", "backend_for"]


class Backend:
    """numpy operations; :class:`TorchBackend` overrides what torch spells differently."""

    xp: Any = np
    is_torch = False

    def asarray(self, a: Any) -> Any:
        return np.asarray(a, dtype=np.float64)

    def to_numpy(self, a: Any) -> np.ndarray:
        return np.asarray(a)

    def index(self, idx: np.ndarray) -> Any:
        return idx

    def clip(self, x: Any, lo: Any, hi: Any) -> Any:
        return np.clip(x, lo, hi)

    def floor(self, x: Any, value: float) -> Any:
        return np.maximum(x, value)

    def full(self, n: int, value: float) -> Any:
        return np.full(n, value)

    def arange(self, n: int) -> Any:
        return np.arange(n)

    def copy(self, x: Any) -> Any:
        return x.copy()

    def sqrt(self, x: Any) -> Any:
        return np.sqrt(x)

    def arctan2(self, y: Any, x: Any) -> Any:
        return np.arctan2(y, x)

    def zeros_like(self, x: Any) -> Any:
        return np.zeros_like(x)

    def concat(self, parts: list[Any]) -> Any:
        return np.concatenate(parts, -1)

    def concat0(self, parts: list[Any]) -> Any:
        return np.concatenate(parts, 0)


class TorchBackend(Backend):
    is_torch = True

    def __init__(self, device: Any) -> None:
        import torch

        self.xp = torch
        self.device = device
        self._cpu = torch.device(device).type == "cpu"

    def asarray(self, a: Any) -> Any:
        return self.xp.as_tensor(np.array(a, dtype=np.float64), device=self.device)

    def to_numpy(self, a: Any) -> np.ndarray:
        return a.detach().cpu().numpy()

    def index(self, idx: np.ndarray) -> Any:
        return self.xp.as_tensor(idx, device=self.device)

    def clip(self, x: Any, lo: Any, hi: Any) -> Any:
        return self.xp.clamp(x, lo, hi)

    def floor(self, x: Any, value: float) -> Any:
        return self.xp.clamp(x, min=value)

    def full(self, n: int, value: float) -> Any:
        return self.xp.full((n,), value, dtype=self.xp.float64, device=self.device)

    def arange(self, n: int) -> Any:
        return self.xp.arange(n, device=self.device)

    def copy(self, x: Any) -> Any:
        return x.clone()

    # torch's CPU kernels take a vectorised route for most of a tensor and a scalar one for
    # its tail, and their sqrt / atan2 differ in the last bit: a row's bits would depend on
    # its place in the batch.  On the CPU these two run in numpy (zero-copy), elementwise.
    def sqrt(self, x: Any) -> Any:
        if self._cpu:
            return self.xp.from_numpy(np.sqrt(x.numpy()))
        return self.xp.sqrt(x)

    def arctan2(self, y: Any, x: Any) -> Any:
        if self._cpu:
            return self.xp.from_numpy(np.arctan2(y.numpy(), x.numpy()))
        return self.xp.arctan2(y, x)

    def zeros_like(self, x: Any) -> Any:
        return self.xp.zeros_like(x)

    def concat(self, parts: list[Any]) -> Any:
        return self.xp.cat(parts, -1)

    def concat0(self, parts: list[Any]) -> Any:
        return self.xp.cat(parts, 0)


def backend_for(device: Any) -> Backend:
    """numpy for ``None``, torch on ``device`` otherwise."""
    return Backend() if device is None else TorchBackend(device)
