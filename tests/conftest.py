"""Shared fixtures."""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import pytest
from helpers.plugins import install_metadata
from helpers.toy import registered

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = ROOT / "examples" / "plugin"
PROBLEM_PLUGIN = ROOT / "examples" / "problem_plugin"


def _refresh_registries() -> None:
    import fofly
    from fofly.envs import families

    fofly.algorithms.REGISTRY.refresh()
    families.refresh()
    try:
        from fofly.robots import REGISTRY
    except ImportError:
        return
    REGISTRY.refresh()


@pytest.fixture
def fake_site(tmp_path, monkeypatch):
    """A directory on sys.path into which tests write distributions' metadata."""
    site = tmp_path / "site"
    site.mkdir()
    monkeypatch.syspath_prepend(str(site))
    _refresh_registries()
    yield site
    monkeypatch.undo()
    _refresh_registries()


@pytest.fixture
def example_plugin(fake_site, monkeypatch):
    """The example plugin package (examples/plugin) as if pip-installed.

    Its metadata is generated from its own pyproject.toml, so the entry points tested are
    the ones the package declares.
    """
    project = tomllib.loads((PLUGIN / "pyproject.toml").read_text())["project"]
    install_metadata(fake_site, project["name"], project["version"], project["entry-points"])
    monkeypatch.syspath_prepend(str(PLUGIN / "src"))
    _refresh_registries()
    yield project
    for mod in [m for m in sys.modules if m.startswith("fofly_example_plugin")]:
        del sys.modules[mod]


@pytest.fixture
def example_problems(fake_site, monkeypatch):
    """The example problem package (examples/problem_plugin) as if pip-installed: its
    metadata generated from its own pyproject.toml, its source on sys.path."""
    project = tomllib.loads((PROBLEM_PLUGIN / "pyproject.toml").read_text())["project"]
    install_metadata(fake_site, project["name"], project["version"], project["entry-points"])
    monkeypatch.syspath_prepend(str(PROBLEM_PLUGIN / "src"))
    _refresh_registries()
    yield project
    for mod in [m for m in sys.modules if m.startswith("fofly_example_problems")]:
        del sys.modules[mod]


@pytest.fixture
def toy():
    """The ``toy`` test algorithm registered in this process for the test."""
    with registered() as name:
        yield name


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The modules with the most tests marked ``slow`` first, each module's tests kept in
    their order (a stable sort).  pytest-xdist hands whole modules out in this order
    (``--dist loadscope`` in pyproject.toml: a module's fixtures are made once), so the long
    ones start early and the workers finish together instead of one running a long module
    alone at the end."""
    slow: dict[str, int] = {}
    for item in items:
        key = item.nodeid.split("::")[0]
        slow[key] = slow.get(key, 0) + (item.get_closest_marker("slow") is not None)
    items.sort(key=lambda item: -slow[item.nodeid.split("::")[0]])


@pytest.fixture(autouse=True)
def _process_state_left_as_found():
    """No test (and no library code it runs) leaves a signal's handler changed, or fofly's
    compiled kernels without numba's cache: a SIGINT left ignored here is inherited by every
    child the worker starts next, which then cannot be interrupted, and an uncached kernel
    compiles again (14 s for the IK engine) in every later test of the worker."""
    import signal

    from fofly import _jit

    names = ("SIGINT", "SIGTERM")
    before = {n: signal.getsignal(getattr(signal, n)) for n in names}
    caches = [k._cache for k in _jit._KERNELS]
    yield
    changed = [n for n in names if signal.getsignal(getattr(signal, n)) != before[n]]
    for n in changed:
        signal.signal(getattr(signal, n), before[n])
    assert not changed, f"the test left the handler of {', '.join(changed)} changed"
    kept = list(zip(_jit._KERNELS[: len(caches)], caches, strict=True))  # the kernels then
    lost = [k for k, c in kept if k._cache is not c]
    for k, c in kept:
        k._cache = c
    assert not lost, f"the test turned numba's cache off for {len(lost)} kernel(s)"
