"""One entry-point registry mechanism, shared by optimisers and robots.

Names are read from package metadata (``importlib.metadata``) without importing
anything; a plugin is imported on first use.  Built-ins are declared in fofly's own
``pyproject.toml`` under the same groups third-party packages use, so there is one
path for both.  Modelled on pluggy's entry-point loading:

* a name offered by two distributions is a conflict: it is listed as such and
  ``load()`` raises :class:`PluginConflictError` naming both distributions;
* a plugin that fails to import is reported with a warning, listed as broken, and
  never breaks the other plugins;
* ``FOFLY_DISABLE_PLUGIN_AUTOLOAD=1`` switches auto-loading of third-party
  entry points off (fofly's own built-ins stay available); objects registered
  in-process with :meth:`Registry.register` are always available.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

from .errors import FoflyError, UnknownNameError

__all__ = [
    "DISABLE_AUTOLOAD_ENV",
    "PluginConflictError",
    "PluginError",
    "PluginInfo",
    "PluginLoadError",
    "Registry",
    "UnknownPluginError",
]

DISABLE_AUTOLOAD_ENV = "FOFLY_DISABLE_PLUGIN_AUTOLOAD"
_OWN_DIST = "fofly"
_RUNTIME = "<runtime>"


class PluginError(FoflyError, LookupError):
    """Base class of registry errors."""


class UnknownPluginError(PluginError, UnknownNameError, KeyError):
    """No plugin of that name is registered."""


class PluginConflictError(PluginError):
    """Two distributions offer the same name."""


class PluginLoadError(PluginError, ImportError):
    """The plugin's entry point could not be imported."""


@dataclass
class PluginInfo:
    """What the registry knows of one name (read from metadata, not imported)."""

    name: str
    dist: str
    value: str
    status: str = "available"  # available | loaded | broken | conflict
    error: str | None = None
    others: list[str] = field(default_factory=list)  # conflicting distributions


def _autoload_disabled() -> bool:
    return os.environ.get(DISABLE_AUTOLOAD_ENV, "").strip().lower() not in ("", "0", "false", "no")


def _dist_name(ep: metadata.EntryPoint) -> str:
    dist = getattr(ep, "dist", None)
    return dist.name if dist is not None and dist.name else "<unknown>"


class Registry:
    """Plugins of one entry-point group, e.g. ``fofly.algorithms``."""

    def __init__(self, group: str, kind: str) -> None:
        self.group = group
        self.kind = kind
        self._infos: dict[str, PluginInfo] | None = None
        self._eps: dict[str, metadata.EntryPoint] = {}
        self._objects: dict[str, Any] = {}
        self._runtime: dict[str, PluginInfo] = {}

    # -- discovery ---------------------------------------------------------------------
    def refresh(self) -> None:
        """Forget everything read from metadata (in-process registrations stay)."""
        self._infos, self._eps = None, {}
        self._objects = {n: o for n, o in self._objects.items() if n in self._runtime}

    def _scan(self) -> dict[str, PluginInfo]:
        if self._infos is not None:
            return self._infos
        infos: dict[str, PluginInfo] = {}
        disabled = _autoload_disabled()
        seen: set[tuple[str, str, str]] = set()
        for ep in metadata.entry_points(group=self.group):
            dist = _dist_name(ep)
            if disabled and dist != _OWN_DIST:
                continue
            key = (ep.name, ep.value, dist)
            if key in seen:  # the same distribution seen twice on sys.path
                continue
            seen.add(key)
            name = ep.name.lower()
            if name in infos:
                first = infos[name]
                if dist not in first.others and dist != first.dist:
                    first.others.append(dist)
                first.status = "conflict"
                first.error = (
                    f"{self.kind} {name!r} is offered by more than one distribution: "
                    f"{', '.join([first.dist, *first.others])}; uninstall one of them"
                )
                continue
            infos[name] = PluginInfo(name=name, dist=dist, value=ep.value)
            self._eps[name] = ep
        for name, info in self._runtime.items():
            infos[name] = info  # registered in-process: it wins (register checked clashes)
        self._infos = infos
        return infos

    def available(self) -> dict[str, PluginInfo]:
        """All names with their distribution and status, sorted by name; imports nothing."""
        return {n: self._scan()[n] for n in sorted(self._scan())}

    def names(self) -> list[str]:
        """Names that can be loaded (not broken, not in conflict)."""
        return [n for n, i in self.available().items() if i.status in ("available", "loaded")]

    # -- loading -------------------------------------------------------------------------
    def load(self, name: str) -> Any:
        """Import and return the object registered under ``name`` (case-insensitive)."""
        if not isinstance(name, str):
            raise TypeError(f"{self.kind} name must be a str, got {type(name).__name__}")
        infos = self._scan()
        key = name.lower()
        if key not in infos:
            raise UnknownPluginError(self.kind, name, infos)
        info = infos[key]
        if info.status == "conflict":
            raise PluginConflictError(info.error)
        if key in self._objects:
            return self._objects[key]
        if info.status == "broken":
            raise PluginLoadError(info.error)
        try:
            obj = self._eps[key].load()
        except Exception as exc:  # a broken plugin must not take the others down
            info.status = "broken"
            info.error = (
                f"{self.kind} {key!r} from {info.dist} ({info.value}) failed to import: "
                f"{type(exc).__name__}: {exc}"
            )
            warnings.warn(info.error, RuntimeWarning, stacklevel=2)
            raise PluginLoadError(info.error) from exc
        info.status = "loaded"
        self._objects[key] = obj
        return obj

    def load_all(self) -> dict[str, Any]:
        """Import every plugin; broken ones are warned about and skipped."""
        out = {}
        for name in self.names():
            try:
                out[name] = self.load(name)
            except PluginLoadError:
                continue
        return out

    def register(self, name: str, obj: Any, *, replace: bool = False) -> None:
        """Register ``obj`` under ``name`` in this process (no packaging needed)."""
        key = name.lower()
        infos = self._scan()
        if key in infos and not replace:
            raise PluginConflictError(
                f"{self.kind} {key!r} is already registered by {infos[key].dist}; "
                "pass replace=True to override it in this process"
            )
        value = f"{getattr(obj, '__module__', '?')}:{getattr(obj, '__qualname__', repr(obj))}"
        info = PluginInfo(name=key, dist=_RUNTIME, value=value, status="loaded")
        infos[key] = info
        self._objects[key] = obj
        self._runtime[key] = info

    def unregister(self, name: str) -> None:
        """Remove a name registered in-process with :meth:`register`."""
        key = name.lower()
        if key not in self._runtime:
            raise UnknownPluginError(
                self.kind,
                name,
                self._runtime,
                message=f"{self.kind} {name!r} was not registered in-process",
            )
        del self._runtime[key]
        self._objects.pop(key, None)
        self.refresh()
