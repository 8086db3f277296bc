"""Tables from a results file, in the layout of the paper's Tables 3, 4, 5 and 6.

* **Table 3 layout** (the benchmark functions, any D / pop / budget): one block of rows per
  function (Best, Mean, Worst, Std, SR), one column per algorithm, each measured value
  followed by the paper's in parentheses where the paper has one.
* **Shifted functions**: the same layout; beside each value, in brackets, the same
  algorithm's value on the unshifted function at the same settings (the origin bias).
* **Table 4 layout** (IK and any other single problem): rows Best, Worst, Mean, Std, SR.
* **Tables 5 and 6** (IK): the joint vector of each algorithm's best run and its pose
  errors, desired minus actual (``T* - T``, rotation entries n, o, a and position p in mm).

Every table has a Markdown form (4 significant digits) and a CSV form (full precision,
the paper's value in its own column).  The report is a pure function of the records: the
same results give the same files, whatever order the runs finished in.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import paper
from .grid import ALGORITHMS, AlgorithmSpec, display_name
from .plots import DEFAULT_FLOOR, plot_convergence
from .results import ResultsError, RunRecord
from .stats import DEFAULT_SR_THRESHOLD, Experiment, Stats, group_records, summarize

__all__ = [
    "Section",
    "Table",
    "build_sections",
    "fmt",
    "write_report",
]

TABLE3_STATS = ("Best", "Mean", "Worst", "Std", "SR")
TABLE4_STATS = ("Best", "Worst", "Mean", "Std", "SR")
_T6_LABELS = {
    **{k: f"{k[0]}_{k[1]}* - {k[0]}_{k[1]}" for k in paper.TABLE6_ENTRIES},
    **{k: f"{k[0]}_{k[1]}* - {k[0]}_{k[1]} (mm)" for k in ("px", "py", "pz")},
    "position": "\\|p* - p\\| (mm)",
    "orientation": "angle(R*ᵀR) (rad)",
}


def _paper_pose(algorithm: str, key: str) -> float | None:
    """A Table 6 entry of the paper; the norms computed from its entries."""
    row = paper.TABLE6.get(algorithm)
    if row is None:
        return None
    if key == "position":
        return math.sqrt(sum(row[k] ** 2 for k in ("px", "py", "pz")))
    if key == "orientation":
        s = math.sqrt(sum(row[k] ** 2 for k in paper.TABLE6_ENTRIES[:9])) / math.sqrt(8.0)
        return 2.0 * math.asin(min(s, 1.0))
    return row[key]


def fmt(v: float | None) -> str:
    """4 significant digits; exact 0 as ``0``; ``—`` for a missing value."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    if v == 0:
        return "0"
    if 1e-3 <= abs(v) < 1e4:
        return f"{v:.4g}"
    return f"{v:.3e}"


def _fmt_stat(stat: str, v: float | None) -> str:
    if stat == "SR" and v is not None:
        return f"{v:.0f}%"
    return fmt(v)


@dataclass
class Table:
    """One table: Markdown cells and a CSV twin with full-precision numbers."""

    slug: str
    title: str
    caption: str
    header: list[str]
    rows: list[list[str]]
    csv_header: list[str]
    csv_rows: list[list[Any]]

    def markdown(self) -> str:
        out = (
            [f"### {self.title}", "", self.caption, ""]
            if self.caption
            else [f"### {self.title}", ""]
        )
        out.append("| " + " | ".join(self.header) + " |")
        out.append("|" + "|".join(" --- " for _ in self.header) + "|")
        out += ["| " + " | ".join(r) + " |" for r in self.rows]
        return "\n".join(out) + "\n"

    def csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.csv_header)
        for row in self.csv_rows:
            w.writerow(
                ["" if v is None else (repr(float(v)) if isinstance(v, float) else v) for v in row]
            )
        return buf.getvalue()


@dataclass
class Section:
    """A group of experiments shown together: its tables and its convergence figure."""

    slug: str
    title: str
    tables: list[Table]
    panels: list[tuple[str, list[Stats]]]
    stats: dict[Experiment, dict[AlgorithmSpec, Stats]] = field(default_factory=dict)


def _algo_order(algos: Iterable[AlgorithmSpec]) -> list[AlgorithmSpec]:
    def key(a: AlgorithmSpec) -> tuple[float, str]:
        rank = ALGORITHMS.index(a.name) if a.name in ALGORITHMS else len(ALGORITHMS)
        return (rank + (0.5 if a.hyper else 0.0), a.label)

    return sorted(set(algos), key=key)


def _paper3(exp: Experiment, algo: AlgorithmSpec, stat: str) -> float | None:
    key = exp.problem.paper_key
    if key is None or algo.hyper or stat == "SR":
        return None
    return paper.TABLE3.get(key, {}).get(display_name(algo.name), {}).get(stat)


def _is_paper_ik(exp: Experiment) -> bool:
    return exp.problem.name == "YuMiIK" and not exp.problem.kwargs


def _paper4(exp: Experiment, algo: AlgorithmSpec, stat: str) -> float | None:
    if not _is_paper_ik(exp) or algo.hyper:
        return None
    row = paper.TABLE4.get(display_name(algo.name))
    if row is None:
        return None
    return row["SR_percent"] if stat == "SR" else row[stat]


def _settings_text(exps: Sequence[Experiment], stats: Iterable[Stats]) -> str:
    e = exps[0]
    ns = sorted({s.n for s in stats})
    runs = f"{ns[0]} runs" if len(ns) == 1 else f"{ns[0]}-{ns[-1]} runs"
    dims = sorted({d for x in exps if (d := x.problem.kwargs.get("dim")) is not None})
    dtext = f"D = {dims[0]}, " if len(dims) == 1 else ""
    return f"{dtext}population {e.pop_size}, {e.max_iter} iterations, {runs} per algorithm"


def _kwargs_text(exp: Experiment) -> str:
    kw = {k: v for k, v in exp.problem.kwargs.items() if k != "dim"}
    return ",".join(f"{k}={v}" for k, v in sorted(kw.items()))


def _stats_grid(
    algos: dict[AlgorithmSpec, list[RunRecord]], threshold: float
) -> dict[AlgorithmSpec, Stats]:
    return {a: summarize(runs, threshold) for a, runs in algos.items()}


def _table3(
    slug: str,
    title: str,
    exps: list[Experiment],
    stats: dict[Experiment, dict[AlgorithmSpec, Stats]],
    beside: Any,
    beside_name: str,
    threshold: float,
) -> Table:
    algos = _algo_order(a for e in exps for a in stats[e])
    header = ["Function", "", *[a.label for a in algos]]
    csv_header = ["problem", "paper_key", "stat"]
    for a in algos:
        csv_header += [a.label, f"{a.label} ({beside_name})"]
    rows, csv_rows = [], []
    for e in exps:
        name = e.problem.paper_key or e.problem.function or e.problem.name
        if e.problem.name.startswith("Shifted"):
            name = f"{e.problem.function} shifted"
        for stat in TABLE3_STATS:
            cells = [f"{name}" if stat == "Best" else "", stat]
            crow: list[Any] = [e.problem.name, e.problem.paper_key or "", stat]
            for a in algos:
                s = stats[e].get(a)
                v = None if s is None else s.value(stat)
                b = beside(e, a, stat)
                text = _fmt_stat(stat, v)
                if b is not None:
                    text += (
                        f" ({_fmt_stat(stat, b)})"
                        if beside_name == "paper"
                        else f" [{_fmt_stat(stat, b)}]"
                    )
                cells.append(text)
                crow += [v, b]
            rows.append(cells)
            csv_rows.append(crow)
    cap = f"{_settings_text(exps, [s for e in exps for s in stats[e].values()])}. "
    cap += f"SR: share of runs with f - f* <= {threshold:g}. "
    if beside_name == "paper":
        cap += (
            "In parentheses: the paper's Table 3 (D = 30, population 60, 1000 iterations, 50 runs)."
        )
    else:
        cap += (
            f"In brackets: the same algorithm on the {beside_name} function at the same settings."
        )
    kw = _kwargs_text(exps[0])
    if kw:
        cap += f" Problem settings: {kw}."
    return Table(slug, title, cap, header, rows, csv_header, csv_rows)


def _table4(
    slug: str, exp: Experiment, stats: dict[AlgorithmSpec, Stats], threshold: float
) -> Table:
    algos = _algo_order(stats)
    header = ["", *[a.label for a in algos]]
    csv_header = ["stat"]
    for a in algos:
        csv_header += [a.label, f"{a.label} (paper)"]
    rows, csv_rows = [], []
    for stat in TABLE4_STATS:
        cells = [stat if stat != "SR" else "SR (%)"]
        crow: list[Any] = [stat]
        for a in algos:
            v = stats[a].value(stat)
            b = _paper4(exp, a, stat)
            text = _fmt_stat(stat, v) + (f" ({_fmt_stat(stat, b)})" if b is not None else "")
            cells.append(text)
            crow += [v, b]
        rows.append(cells)
        csv_rows.append(crow)
    cap = f"{exp.problem.label}: {_settings_text([exp], stats.values())}. "
    cap += f"SR: share of runs with f - f* <= {threshold:g}."
    if _is_paper_ik(exp):
        cap += " In parentheses: the paper's Table 4 (population 100, 1000 iterations, 50 runs)."
    return Table(
        slug, f"Table 4 layout: {exp.problem.label}", cap, header, rows, csv_header, csv_rows
    )


def _pose_errors(problem: Any, x: Sequence[float]) -> dict[str, float] | None:
    """Table 6 entries (desired - actual, position in mm) of joint vector ``x``, plus the
    position error (mm) and orientation error (rad), if the problem offers them."""
    entries = getattr(problem, "pose_error_entries", None)
    if entries is None:
        return None
    q = np.asarray(x, dtype=np.float64)
    out = dict(zip(paper.TABLE6_ENTRIES, np.asarray(entries(q)).tolist(), strict=True))
    pos, ang = problem.pose_errors(q)
    out["position"], out["orientation"] = float(pos), float(ang)
    return out


def _table5_6(slug: str, exp: Experiment, stats: dict[AlgorithmSpec, Stats]) -> list[Table]:
    algos = _algo_order(stats)
    problem = exp.problem.make()
    paper_ik = _is_paper_ik(exp)
    names = [a.label for a in algos]
    # Table 5: the best run's joint vector
    dim = len(stats[algos[0]].best_run.best_x)
    rows5, csv5 = [], []
    for j in range(dim):
        cells, crow = [f"θ{j + 1} (rad)"], [f"theta{j + 1}"]
        for a in algos:
            v = stats[a].best_run.best_x[j]
            b = paper.TABLE5.get(display_name(a.name)) if paper_ik and not a.hyper else None
            bj = b[j] if b is not None and j < len(b) else None
            cells.append(fmt(v) + (f" ({fmt(bj)})" if bj is not None else ""))
            crow += [v, bj]
        rows5.append(cells)
        csv5.append(crow)
    cells, crow = ["fitness"], ["fitness"]
    for a in algos:
        run = stats[a].best_run
        cells.append(fmt(run.best_f) + f" (seed {run.seed})")
        crow += [run.best_f, None]
    rows5.append(cells)
    csv5.append(crow)
    csv_head = ["entry"]
    for n in names:
        csv_head += [n, f"{n} (paper)"]
    cap5 = "The joint vector of each algorithm's best run (its seed in the last row)."
    if paper_ik:
        cap5 += " In parentheses: the paper's Table 5 (one best solution per algorithm)."
    t5 = Table(
        f"{slug}_table5",
        f"Table 5 layout: best solutions, {exp.problem.label}",
        cap5,
        ["", *names],
        rows5,
        csv_head,
        csv5,
    )
    errs = {a: _pose_errors(problem, stats[a].best_run.best_x) for a in algos}
    if any(e is None for e in errs.values()):
        return [t5]
    rows6, csv6 = [], []
    for k in (*paper.TABLE6_ENTRIES, "position", "orientation"):
        cells, crow = [_T6_LABELS[k]], [k]
        for a in algos:
            v = errs[a][k]  # type: ignore[index]
            b = _paper_pose(display_name(a.name), k) if paper_ik and not a.hyper else None
            cells.append(fmt(v) + (f" ({fmt(b)})" if b is not None else ""))
            crow += [v, b]
        rows6.append(cells)
        csv6.append(crow)
    cap6 = (
        "Pose errors of the Table 5 solutions, desired minus actual (T* - T), and their "
        "position norm and rotation angle (for the paper's, computed from its printed entries)."
    )
    if paper_ik:
        cap6 += " In parentheses: the paper's Table 6."
    t6 = Table(
        f"{slug}_table6",
        f"Table 6 layout: pose errors, {exp.problem.label}",
        cap6,
        ["", *names],
        rows6,
        csv_head,
        csv6,
    )
    return [t5, t6]


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text.lower()).strip("_")


def _settings_slug(e: Experiment, extra: str = "") -> str:
    kw = {k: v for k, v in e.problem.kwargs.items() if k != "dim"}
    dim = e.problem.kwargs.get("dim")
    parts = [f"d{dim}"] if dim is not None else []
    parts += [f"m{e.pop_size}", f"t{e.max_iter}"]
    parts += [_slug(f"{k}{v}") for k, v in sorted(kw.items())]
    return "_".join(([extra] if extra else []) + parts)


def build_sections(
    records: Iterable[RunRecord], threshold: float = DEFAULT_SR_THRESHOLD
) -> list[Section]:
    """The report's sections: functions (Table 3), shifted functions, IK (Tables 4-6), other."""
    threshold = _check_threshold(threshold)
    groups = group_records(records)
    stats = {e: _stats_grid(a, threshold) for e, a in groups.items()}

    def settings(e: Experiment) -> tuple:
        kw = tuple(sorted((k, repr(v)) for k, v in e.problem.kwargs.items()))
        return (e.pop_size, e.max_iter, kw)

    plain: dict[tuple, list[Experiment]] = {}
    shifted: dict[tuple, list[Experiment]] = {}
    single: list[Experiment] = []
    for e in stats:
        if e.problem.paper_key is not None:
            plain.setdefault(settings(e), []).append(e)
        elif e.problem.function is not None:
            shifted.setdefault(settings(e), []).append(e)
        else:
            single.append(e)
    fkeys = list(paper.TABLE2_SEARCH_SPACE)
    from ..envs.functions import FUNCTIONS

    fnames = list(FUNCTIONS)
    sections: list[Section] = []
    for key in sorted(plain):
        exps = sorted(plain[key], key=lambda e: fkeys.index(e.problem.paper_key))
        slug = _settings_slug(exps[0], "functions")
        t = _table3(
            slug, "Table 3 layout: benchmark functions", exps, stats, _paper3, "paper", threshold
        )
        panels = [(f"{e.problem.paper_key} {e.problem.name}", _ordered(stats[e])) for e in exps]
        sections.append(
            Section(slug, "Benchmark functions", [t], panels, {e: stats[e] for e in exps})
        )
    for key in sorted(shifted):
        exps = sorted(shifted[key], key=lambda e: fnames.index(e.problem.function))

        def unshifted(e: Experiment, a: AlgorithmSpec, stat: str) -> float | None:
            kw = {k: v for k, v in e.problem.kwargs.items() if k == "dim"}
            for u in stats:
                if (
                    u.problem.name == e.problem.function
                    and u.problem.kwargs == kw
                    and (u.pop_size, u.max_iter) == (e.pop_size, e.max_iter)
                    and a in stats[u]
                ):
                    return stats[u][a].value(stat)
            return None

        slug = _settings_slug(exps[0], "shifted")
        t = _table3(
            slug, "Shifted functions f(x - o)", exps, stats, unshifted, "unshifted", threshold
        )
        panels = [(f"{e.problem.function} shifted", _ordered(stats[e])) for e in exps]
        sections.append(
            Section(slug, "Shifted functions", [t], panels, {e: stats[e] for e in exps})
        )
    for e in sorted(single, key=lambda e: (e.problem.label, e.pop_size, e.max_iter)):
        slug = _settings_slug(e, _slug(e.problem.name))
        tables = [_table4(slug, e, stats[e], threshold)]
        if e.problem.is_ik:
            tables += _table5_6(slug, e, stats[e])
        sections.append(
            Section(
                slug,
                e.problem.label,
                tables,
                [(e.problem.label, _ordered(stats[e]))],
                {e: stats[e]},
            )
        )
    return sections


def _ordered(stats: dict[AlgorithmSpec, Stats]) -> list[Stats]:
    return [stats[a] for a in _algo_order(stats)]


def _check_threshold(threshold: Any) -> float:
    if isinstance(threshold, bool) or not isinstance(threshold, int | float):
        raise ValueError(f"SR threshold must be a number, got {threshold!r}")
    if math.isnan(threshold):
        raise ValueError("SR threshold must be a number, got nan")
    return float(threshold)


def require_runs(records: Iterable[RunRecord]) -> list[RunRecord]:
    """The records as a list; ``ResultsError`` when there are none to report on."""
    records = list(records)
    if not records:
        raise ResultsError("the results hold no runs: nothing to report")
    return records


def write_report(
    records: Iterable[RunRecord],
    out_dir: str | os.PathLike[str],
    *,
    threshold: float = DEFAULT_SR_THRESHOLD,
    figures: bool = True,
    floor: float = DEFAULT_FLOOR,
) -> list[Path]:
    """Write ``report.md``, one CSV per table and one PNG per section into ``out_dir``."""
    records = require_runs(records)
    sections = build_sections(records, threshold)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    md = ["# fofly benchmark report", ""]
    md.append(f"{len(records)} runs. Values: final best fitness of each run.")
    md.append("")
    for sec in sections:
        md += [f"## {sec.title}", ""]
        for t in sec.tables:
            md.append(t.markdown())
            p = out / f"{t.slug}.csv"
            p.write_text(t.csv())
            written.append(p)
            md.append(f"CSV: [{p.name}]({p.name})")
            md.append("")
        if figures:
            p = plot_convergence(sec.panels, out / f"{sec.slug}.png", floor=floor, title=sec.title)
            written.append(p)
            md += [f"![convergence: {sec.title}]({p.name})", ""]
    p = out / "report.md"
    p.write_text("\n".join(md).rstrip() + "\n")
    written.insert(0, p)
    return written
