"""Markdown helpers for tests: compare tables whatever their column padding."""

from __future__ import annotations

import re


def squash(text: str) -> str:
    """``text`` with every run of spaces (tabulate's padding) made one space; ``|-----|``
    rules as ``|---|``."""
    return re.sub(r"-{3,}", "---", re.sub(r" +", " ", text))
