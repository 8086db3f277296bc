"""Fake installed distributions for the plugin tests: metadata and modules in a site dir."""

from __future__ import annotations

import textwrap
from pathlib import Path


def install_metadata(site: Path, name: str, version: str, entry_points: dict) -> None:
    """Write a minimal ``*.dist-info`` (METADATA + entry_points.txt) into ``site``."""
    info = site / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    lines = []
    for group, eps in entry_points.items():
        lines.append(f"[{group}]")
        lines += [f"{k} = {v}" for k, v in eps.items()]
        lines.append("")
    (info / "entry_points.txt").write_text("\n".join(lines))


def write_module(site: Path, name: str, body: str) -> None:
    """Write module ``name`` (``body``, dedented) into ``site`` (a directory on sys.path)."""
    (site / f"{name}.py").write_text(textwrap.dedent(body))
