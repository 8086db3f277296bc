"""Fixtures of the IK tests."""

from __future__ import annotations

import functools

import pytest

import fofly


@pytest.fixture(scope="module", params=["numba", "array"])
def solve(request):
    """fofly.ik.solve on one engine: every behaviour that uses it holds on both."""
    return functools.partial(fofly.ik.solve, engine=request.param)
