"""Convergence figures (the paper's Figures 5 and 6) as PNG, with matplotlib's Agg backend.

One panel per problem; one line per algorithm: ``log10`` of the mean best-so-far fitness
(over the runs) against the iteration (0 = after initialisation), as in the paper.
``log10(0)`` is ``-inf``: values below ``floor`` (default: the smallest normal float64,
2.2e-308, so log10 = -307.65) are drawn at the floor, and the axis label says so.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .._optional import require
from .stats import Stats

__all__ = ["DEFAULT_FLOOR", "plot_convergence"]

#: Values below this are drawn at it (log10 of an exact 0 would be -inf).
DEFAULT_FLOOR = float(np.finfo(np.float64).tiny)

# the paper's algorithms (at their default settings) in fixed colours, the DE baseline dashed;
# anything else dotted
_LABEL_STYLES = {
    "FOA": ("tab:blue", "-"),
    "LGMS-FOA": ("tab:orange", "-"),
    "AE-LGMS-FOA": ("tab:green", "-"),
    "IFOA": ("tab:purple", "-"),
    "SFOA": ("tab:brown", "-"),
    "HMFOA": ("tab:red", "-"),
    "scipy-DE": ("black", "--"),
}


def plot_convergence(
    panels: Sequence[tuple[str, Sequence[Stats]]],
    path: str | os.PathLike[str],
    *,
    floor: float = DEFAULT_FLOOR,
    title: str | None = None,
) -> Path:
    """Write a PNG with one panel per ``(panel title, [Stats of each algorithm])``."""
    if not panels:
        raise ValueError("nothing to plot: no panels")
    if not (isinstance(floor, float | int) and floor > 0 and math.isfinite(floor)):
        raise ValueError(f"floor must be a positive finite number, got {floor!r}")
    require("matplotlib", "plot", "figures")
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    n = len(panels)
    cols = min(4, n)
    rows = math.ceil(n / cols)
    labels = list(dict.fromkeys(s.algorithm.label for _, stats in panels for s in stats))
    width = max(3.6 * cols + 0.4, 6.0)
    ncol = min(len(labels), 7, max(2, int(width // 1.5)))
    height = 2.9 * rows + 0.5 + 0.2 * math.ceil(len(labels) / ncol)
    fig, axes = plt.subplots(
        rows, cols, figsize=(width, height), squeeze=False, layout="constrained"
    )
    others = [lb for lb in labels if lb not in _LABEL_STYLES]
    styles = dict(_LABEL_STYLES)
    styles |= {lb: (f"C{7 + i % 3}", ":") for i, lb in enumerate(others)}
    for ax, (name, stats) in zip(axes.flat, panels, strict=False):
        for s in stats:
            y = np.log10(np.maximum(s.mean_curve, floor))
            colour, style = styles[s.algorithm.label]
            ax.plot(np.arange(len(y)), y, style, color=colour, lw=1.3, label=s.algorithm.label)
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("iteration", fontsize=8)
        ax.set_ylabel("log10 mean best fitness", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    handles = {}
    for ax in axes.flat:
        for h, lb in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lb, h)
    fig.legend(
        [handles[lb] for lb in labels],
        labels,
        loc="outside lower center",
        ncol=ncol,
        fontsize=8,
    )
    sup = title or ""
    sup += (
        f"{' — ' if sup else ''}values below {floor:.3g} drawn at log10 = {math.log10(floor):.2f}"
    )
    fig.suptitle(sup, fontsize=9)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)
    return path
