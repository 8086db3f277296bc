"""The example plugin's robot: a planar two-link arm, shipped as a URDF file.

Declared in this package's pyproject under the entry-point group ``fofly.robots``::

    [project.entry-points."fofly.robots"]
    two-link = "fofly_example_plugin.robot:two_link"

so ``fofly.robots.make("two-link")`` and ``gymnasium.make("fofly/IK-v0", robot="two-link")``
find it once the package is installed; fofly itself is not touched.
"""

from __future__ import annotations

from importlib.resources import files

from fofly.robots import from_urdf


def two_link():
    """The two-link arm of ``two_link.urdf`` (metres), end link ``tip``."""
    text = files(__package__).joinpath("two_link.urdf").read_text(encoding="utf-8")
    return from_urdf(text, end_link="tip", name="two-link", length_unit="m")
