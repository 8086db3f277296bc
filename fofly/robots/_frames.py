"""pytorch-kinematics frames that copy without recursion (imported with torch, on first use).

pytorch-kinematics' ``SerialChain`` deep-copies every frame of the path with
``copy.deepcopy``, and a frame's copy copies its whole subtree: ``n^2 / 2`` frame copies for
an ``n``-joint chain, and a Python recursion about five calls deep per joint, which raised
``RecursionError`` at about 160 joints.  :class:`ChainFrame` copies iteratively, and while
:func:`relinking` is active (only around the ``SerialChain`` constructor, which replaces
every copied frame's children anyway) it leaves the children out of the copy: the chain is
built in linear time.  Outside that context a deep copy is a full, independent copy.
"""

from __future__ import annotations

import contextlib
import contextvars
import copy
from collections.abc import Iterator
from typing import Any

from pytorch_kinematics.frame import Frame

__all__ = ["ChainFrame", "relinking"]

_RELINKING: contextvars.ContextVar[bool] = contextvars.ContextVar(
    "fofly_frames_relinking", default=False
)


@contextlib.contextmanager
def relinking() -> Iterator[None]:
    """While active, a deep copy of a :class:`ChainFrame` has no children (the caller relinks
    them, as ``SerialChain.__init__`` does)."""
    token = _RELINKING.set(True)
    try:
        yield
    finally:
        _RELINKING.reset(token)


class ChainFrame(Frame):
    """A ``Frame`` whose deep copy walks its subtree with a loop, not recursion."""

    def _copy_node(self, memo: dict[int, Any]) -> ChainFrame:
        new = self.__class__.__new__(self.__class__)
        memo[id(self)] = new
        for key, value in self.__dict__.items():
            if key != "children":
                setattr(new, key, copy.deepcopy(value, memo))
        new.children = []
        return new

    def __deepcopy__(self, memo: dict[int, Any]) -> ChainFrame:
        root = self._copy_node(memo)
        if _RELINKING.get():
            return root
        stack = [(self, root)]
        while stack:
            src, dst = stack.pop()
            for child in src.children:
                if id(child) in memo:
                    dst.children.append(memo[id(child)])
                elif isinstance(child, ChainFrame):
                    dup = child._copy_node(memo)
                    dst.children.append(dup)
                    stack.append((child, dup))
                else:  # a plain pytorch-kinematics frame below: its own deepcopy
                    dst.children.append(copy.deepcopy(child, memo))
        return root
