"""One entry-point registry mechanism, shared by optimisers and robots.

Names are read from package metadata (``importlib.metadata``) without importing
anything; a plugin is imported on first use.  Built-ins are declared in fofly's own
``pyproject.toml`` under the same groups third-party packages use, so there is one
path for both.  Modelled on pluggy's entry-point loading:

* a name offered by two third-party distributions is a conflict: it is listed as such and
  ``load()`` raises :class:`PluginConflictError` naming both distributions;
* a third-party name equal to one of fofly's built-ins does not disable the built-in: the
  built-in wins, and a warning names both distributions;
* a plugin that fails to import (any exception, ``SystemExit`` included; only
  ``KeyboardInterrupt`` passes through) is reported with a warning, listed as broken, and
  never breaks the other plugins;
* what a plugin's entry point gives is checked by the registry's ``validator`` (e.g. an
  ``Algorithm`` subclass): anything else is listed as broken and :class:`PluginTypeError`
  says what was expected;
* ``FOFLY_DISABLE_PLUGIN_AUTOLOAD=1`` switches auto-loading of third-party
  entry points off (fofly's own built-ins stay available); objects registered
  in-process with :meth:`Registry.register` are always available.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

from .errors import ArgumentTypeError, FoflyError, UnknownNameError

__all__ = [
    "DISABLE_AUTOLOAD_ENV",
    "PluginConflictError",
    "PluginError",
    "PluginInfo",
    "PluginLoadError",
    "PluginTypeError",
    "Registry",
    "UnknownPluginError",
    "Validator",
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


class PluginTypeError(PluginError, TypeError):
    """The plugin's entry point imported, but is not what its group expects."""


#: Checks what an entry point gave (the object itself); raises ``TypeError`` saying what the
#: group expects.  ``None`` accepts anything.
Validator = Callable[[Any], None]

#: Exceptions a plugin's import may raise that are *not* isolated (the user asked to stop).
_NOT_ISOLATED = (KeyboardInterrupt,)


@dataclass
class PluginInfo:
    """What the registry knows of one name (read from metadata, not imported)."""

    name: str
    dist: str
    value: str
    status: str = "available"  # available | loaded | broken | conflict
    error: str | None = None
    others: list[str] = field(default_factory=list)  # conflicting distributions
    shadowed: list[str] = field(default_factory=list)  # third parties a built-in wins over


def _autoload_disabled() -> bool:
    return os.environ.get(DISABLE_AUTOLOAD_ENV, "").strip().lower() not in ("", "0", "false", "no")


def _dist_name(ep: metadata.EntryPoint) -> str:
    dist = getattr(ep, "dist", None)
    return dist.name if dist is not None and dist.name else "<unknown>"


class Registry:
    """Plugins of one entry-point group, e.g. ``fofly.algorithms``.

    ``validator`` checks every object the group hands out (loaded from an entry point or
    given to :meth:`register`): it raises ``TypeError`` for one of the wrong kind.
    """

    def __init__(self, group: str, kind: str, validator: Validator | None = None) -> None:
        self.group = group
        self.kind = kind
        self.validator = validator
        self._infos: dict[str, PluginInfo] | None = None
        self._eps: dict[str, metadata.EntryPoint] = {}
        self._objects: dict[str, Any] = {}
        self._runtime: dict[str, PluginInfo] = {}
        self._failed: dict[str, type[PluginError]] = {}  # name -> the error it failed with

    # -- discovery ---------------------------------------------------------------------
    def refresh(self) -> None:
        """Forget everything read from metadata (in-process registrations stay)."""
        self._infos, self._eps, self._failed = None, {}, {}
        self._objects = {n: o for n, o in self._objects.items() if n in self._runtime}

    def _scan(self) -> dict[str, PluginInfo]:
        if self._infos is not None:
            return self._infos
        disabled = _autoload_disabled()
        seen: set[tuple[str, str, str]] = set()
        offers: dict[str, list[tuple[str, metadata.EntryPoint]]] = {}
        for ep in metadata.entry_points(group=self.group):
            dist = _dist_name(ep)
            if disabled and dist != _OWN_DIST:
                continue
            key = (ep.name, ep.value, dist)
            if key in seen:  # the same distribution seen twice on sys.path
                continue
            seen.add(key)
            offers.setdefault(ep.name.lower(), []).append((dist, ep))
        infos: dict[str, PluginInfo] = {}
        for name, offered in offers.items():
            own = [o for o in offered if o[0] == _OWN_DIST]
            first_dist, first_ep = own[0] if own else offered[0]
            info = PluginInfo(name=name, dist=first_dist, value=first_ep.value)
            others = list(dict.fromkeys(d for d, _ in offered if d != first_dist))
            if own and others:  # a built-in is never disabled by a third party
                info.shadowed = others
                warnings.warn(
                    f"{self.kind} {name!r} is offered by {', '.join(others)} and by fofly "
                    f"itself; fofly's built-in {first_ep.value} is used, {', '.join(others)}'s "
                    "is ignored (rename it to use it)",
                    RuntimeWarning,
                    stacklevel=3,
                )
            elif others:
                info.others = others
                info.status = "conflict"
                info.error = (
                    f"{self.kind} {name!r} is offered by more than one distribution: "
                    f"{', '.join([first_dist, *others])}; uninstall one of them"
                )
            infos[name] = info
            self._eps[name] = first_ep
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
            raise ArgumentTypeError(f"{self.kind} name must be a str, got {type(name).__name__}")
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
            raise self._failed.get(key, PluginLoadError)(info.error)
        try:
            obj = self._eps[key].load()
        except _NOT_ISOLATED:
            raise
        except BaseException as exc:  # SystemExit too: a plugin must not take the others down
            info.status = "broken"
            info.error = (
                f"{self.kind} {key!r} from {info.dist} ({info.value}) failed to import: "
                f"{type(exc).__name__}: {exc}"
            )
            warnings.warn(info.error, RuntimeWarning, stacklevel=2)
            raise PluginLoadError(info.error) from exc
        problem = self._invalid(obj)
        if problem is not None:
            info.status = "broken"
            info.error = f"{self.kind} {key!r} from {info.dist} ({info.value}) {problem}"
            warnings.warn(info.error, RuntimeWarning, stacklevel=2)
            self._failed[key] = PluginTypeError
            raise PluginTypeError(info.error)
        info.status = "loaded"
        self._objects[key] = obj
        return obj

    def load_all(self) -> dict[str, Any]:
        """Import every plugin; broken ones are warned about and skipped."""
        out = {}
        for name in self.names():
            try:
                out[name] = self.load(name)
            except (PluginLoadError, PluginTypeError):
                continue
        return out

    def _invalid(self, obj: Any) -> str | None:
        """``None`` if the validator accepts ``obj``, else what is wrong with it."""
        if self.validator is None:
            return None
        try:
            self.validator(obj)
        except TypeError as exc:
            return f"is {_describe(obj)}, not what the group {self.group} expects: {exc}"
        return None

    def register(self, name: str, obj: Any, *, replace: bool = False) -> None:
        """Register ``obj`` under ``name`` in this process (no packaging needed)."""
        if not isinstance(name, str) or not name:
            raise ArgumentTypeError(f"{self.kind} name must be a non-empty str, got {name!r}")
        problem = self._invalid(obj)
        if problem is not None:
            raise PluginTypeError(f"{self.kind} {name!r} {problem}")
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


def _describe(obj: Any) -> str:
    """A short description of ``obj`` for messages (never a huge repr)."""
    if isinstance(obj, type):
        return f"the class {obj.__module__}.{obj.__qualname__}"
    text = repr(obj)
    if len(text) > 80:
        text = text[:77] + "..."
    return f"{type(obj).__name__} {text}"
