"""Tables and figures from a results file, grouped by the kind each problem states.

* **Function tables** (problems of kind ``"function"`` or ``"bbob"``, at one D /
  population / budget): one block of rows per problem (Best, Mean, Worst, Std, SR), one
  column per algorithm.
* **Shifted functions** (kind ``"shifted"``): the same layout; beside each value, in
  brackets, the same algorithm's value on the plain problem of the same family at the
  same settings (the origin bias).
* **Single problems** (any other kind): rows Best, Worst, Mean, Std, SR, then the tables
  the problem states for each algorithm's best run: ``problem.report_rows(x)``
  (:meth:`fofly.envs.base.Problem.report_rows`) gives blocks ``(name, title, caption,
  rows)`` with rows ``(key, label, value)``; by default one block of the solution vector,
  rows ``x1 .. xD``.  The first block also gets the run's fitness and seed.
* **Statistics** (``statistics=True``; :func:`write_report` by default): beside each Mean the
  two-sided Wilcoxon rank-sum test against a reference algorithm, Holm-corrected over the
  problems of the table (``+`` better, ``−`` worse, ``≈`` no significant difference), a
  W/T/L row and the Friedman average ranks with the test's p-value
  (:mod:`fofly.bench.compare`); :func:`write_report` adds their CSVs, an ERT table and an
  ECDF figure per section (:mod:`fofly.bench.anytime`).

Published values (a paper's) come from an optional :class:`Reference` and are shown in
parentheses; the bench knows none itself.  Columns are in table order: the algorithms
named in ``order`` first, as listed, then the others by display name, each variant
(hyper-parameters given) after its default.  Every table has a Markdown form (4
significant digits, through ``tabulate``) and a CSV form (full precision, the reference
value in its own column).  The report is a pure function of the records: the same results
give the same files, whatever order the runs finished in.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tabulate import tabulate

from .._io import atomic_write
from ..errors import ArgumentTypeError, ArgumentValueError, check_real
from ..plotting import DEFAULT_FLOOR
from . import escape
from .anytime import DEFAULT_ERT_TARGETS, erts
from .compare import DEFAULT_ALPHA, Comparison, compare
from .escape import csv_row, md
from .grid import AlgorithmSpec, GridError, parse_spec
from .plots import plot_convergence, plot_ecdf
from .results import ResultsError, RunRecord
from .stats import DEFAULT_SR_THRESHOLD, Experiment, Stats, group_records, summarize
from .tally import Tally

__all__ = [
    "MULTI_KINDS",
    "SECTION_TITLES",
    "Reference",
    "Section",
    "Table",
    "algorithm_order",
    "build_sections",
    "ert_table",
    "fmt",
    "report_rows",
    "write_report",
]

FUNCTION_STATS = ("Best", "Mean", "Worst", "Std", "SR")
SINGLE_STATS = ("Best", "Worst", "Mean", "Std", "SR")

#: Problem kinds shown as one table per setting with one block of rows per problem.
MULTI_KINDS = ("function", "bbob", "shifted")
#: Section titles by problem kind (any other kind: one section per problem, its label).
SECTION_TITLES = {
    "function": "Benchmark functions",
    "bbob": "BBOB functions",
    "shifted": "Benchmark functions, shifted",
}


class Reference:
    """Published values shown beside the measured ones; every method may return ``None``.

    Subclass it and override what you have (the paper application's ``PaperReference``
    is one).  ``name`` is how the values are announced: "the paper's".  Packages offer
    one through the ``fofly.references`` entry points (:mod:`fofly.bench.references`).
    """

    name: str = "reference"

    def value(self, exp: Experiment, algorithm: AlgorithmSpec, stat: str) -> float | None:
        """``stat`` (Best, Mean, Worst, Std, SR in percent) of ``algorithm`` on ``exp``."""
        return None

    def caption(self, exp: Experiment) -> str | None:
        """A sentence saying what the parenthesised values of ``exp``'s table are."""
        return None

    def problem_label(self, exp: Experiment) -> str | None:
        """A row label for ``exp``'s problem (e.g. ``"f1"``), else the problem's name."""
        return None

    def entry(
        self, exp: Experiment, algorithm: AlgorithmSpec, block: str, key: str
    ) -> float | None:
        """A published value of row ``key`` in the problem's report block ``block`` (see
        :func:`report_rows`), e.g. ``("solutions", "x1")``."""
        return None


_NONE = Reference()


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

    def markdown(self, heading: str = "###") -> str:
        """The table under a ``heading`` title, its caption, in GitHub Markdown."""
        out = [f"{heading} {self.title}", ""]
        if self.caption:
            out += [self.caption, ""]
        out.append(tabulate(self.rows, self.header, tablefmt="github", disable_numparse=True))
        return "\n".join(out) + "\n"

    def csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(csv_row(self.csv_header))
        for row in self.csv_rows:
            w.writerow(
                csv_row(
                    [
                        "" if v is None else (repr(float(v)) if isinstance(v, float) else v)
                        for v in row
                    ]
                )
            )
        return buf.getvalue()


@dataclass
class Section:
    """A group of experiments shown together: its tables and its convergence figure."""

    slug: str
    title: str
    kind: str
    tables: list[Table]
    panels: list[tuple[str, list[Stats]]]
    stats: dict[Experiment, dict[AlgorithmSpec, Stats]] = field(default_factory=dict)
    #: the rank-sum tests and Friedman ranks of the section's table (``statistics=True``)
    comparison: Comparison | None = None
    #: the algorithms in column order
    algorithms: list[AlgorithmSpec] = field(default_factory=list)
    #: the row label of each problem in the section's table
    labels: dict[Experiment, str] = field(default_factory=dict)

    def label(self, exp: Experiment) -> str:
        """The row label of ``exp`` in the section's table."""
        return self.labels.get(exp, exp.problem.meta.name)


def algorithm_order(
    algos: Iterable[AlgorithmSpec], order: Sequence[str] | None = None
) -> list[AlgorithmSpec]:
    """``algos`` in table order: those named in ``order`` as listed, then by display name;
    a variant (hyper-parameters given) right after its default."""
    rank = {n: i for i, n in enumerate(order or ())}

    def key(a: AlgorithmSpec) -> tuple[int, str, int, str]:
        r = rank.get(a.name, len(rank))
        base = "" if a.name in rank else AlgorithmSpec(a.name).label.lower()
        return (r, base, 1 if a.hyper else 0, json.dumps(a.hyper, sort_keys=True))

    return sorted(set(algos), key=key)


def _settings_text(exps: Sequence[Experiment], stats: Iterable[Stats]) -> str:
    e = exps[0]
    ns = sorted({s.n for s in stats})
    runs = f"{ns[0]} runs" if len(ns) == 1 else f"{ns[0]}-{ns[-1]} runs"
    dims = sorted({d for x in exps if (d := x.problem.kwargs.get("dim")) is not None})
    dtext = f"D = {md(dims[0])}, " if len(dims) == 1 else ""
    return f"{dtext}{e.budget_text}, {runs} per algorithm"


def _kwargs_text(exp: Experiment) -> str:
    kw = {k: v for k, v in exp.problem.kwargs.items() if k != "dim"}
    return md(",".join(f"{k}={v}" for k, v in sorted(kw.items())))


_STD_NOTE = "Std: population standard deviation (ddof = 0)."


def _function_table(
    slug: str,
    title: str,
    exps: list[Experiment],
    stats: dict[Experiment, dict[AlgorithmSpec, Stats]],
    order: Sequence[str] | None,
    reference: Reference,
    unshifted: Any,
    threshold: float,
    comparison: Comparison | None = None,
) -> Table:
    algos = algorithm_order((a for e in exps for a in stats[e]), order)
    beside_name = reference.name if unshifted is None else "unshifted"
    header = ["Function", "", *[md(a.label) for a in algos]]
    csv_header = ["problem", "label", "stat"]
    for a in algos:
        csv_header += [a.label, f"{a.label} ({beside_name})"]
    rows, csv_rows = [], []
    for e in exps:
        name = reference.problem_label(e) or e.problem.meta.name
        for stat in FUNCTION_STATS:
            cells = [md(name) if stat == "Best" else "", stat]
            crow: list[Any] = [e.problem.meta.name, name, stat]
            for a in algos:
                s = stats[e].get(a)
                v = None if s is None else s.value(stat)
                b = reference.value(e, a, stat) if unshifted is None else unshifted(e, a, stat)
                text = _fmt_stat(stat, v)
                if b is not None:
                    b_text = _fmt_stat(stat, b)
                    text += f" ({b_text})" if unshifted is None else f" [{b_text}]"
                cells.append(text + _mark(comparison, e, a, stat))
                crow += [v, b]
            rows.append(cells)
            csv_rows.append(crow)
    if comparison is not None:
        rows += _summary_rows(comparison, algos)
    cap = f"{_settings_text(exps, [s for e in exps for s in stats[e].values()])}. "
    cap += f"SR: share of runs with f - f* <= {threshold:g}. {_STD_NOTE}"
    if unshifted is not None:
        cap += " In brackets: the same algorithm on the unshifted function at the same settings."
    elif (ref := reference.caption(exps[0])) is not None:
        cap += f" {ref}"
    kw = _kwargs_text(exps[0])
    if kw:
        cap += f" Problem settings: {kw}."
    cap += _tests_caption(comparison, len(exps), summary=True)
    return Table(slug, title, cap, header, rows, csv_header, csv_rows)


def _mark(comparison: Comparison | None, e: Experiment, a: AlgorithmSpec, stat: str) -> str:
    if comparison is None or stat != "Mean":
        return ""
    m = comparison.mark(e, a)
    return "" if m is None else f" {m}"


def _summary_rows(comparison: Comparison, algos: Sequence[AlgorithmSpec]) -> list[list[str]]:
    wtl, ranks = ["", "W/T/L"], ["", "Friedman rank"]
    fr = comparison.friedman
    for a in algos:
        counts = comparison.wtl(a)
        wtl.append("ref." if counts is None else "/".join(map(str, counts)))
        rank = None if fr is None else fr.ranks.get(a)
        ranks.append("—" if rank is None else f"{rank:.2f}")
    return [wtl, ranks]


def _tests_caption(comparison: Comparison | None, problems: int, *, summary: bool) -> str:
    if comparison is None:
        return ""
    ref = md(comparison.reference.label)
    over = f"over the {problems} problems of the table" if problems > 1 else "(one problem)"
    text = (
        f" Beside each Mean: two-sided Wilcoxon rank-sum test of the final values against "
        f"{ref}'s, Holm-corrected {over}, alpha = {comparison.alpha:g}: + significantly "
        "better (lower), − significantly worse, ≈ no significant difference."
    )
    if summary:
        fr = comparison.friedman
        p = "n/a" if fr is None or fr.p is None else f"{fr.p:.3g}"
        text += (
            f" W/T/L: how many +, ≈, − against {ref} (ref.). Friedman rank: the average rank "
            f"of the Mean over the {0 if fr is None else fr.problems} problems every "
            f"algorithm ran (1 = best); Friedman test p = {p}."
        )
    return text


def _single_table(
    slug: str,
    exp: Experiment,
    stats: dict[AlgorithmSpec, Stats],
    order: Sequence[str] | None,
    reference: Reference,
    threshold: float,
    comparison: Comparison | None = None,
) -> Table:
    algos = algorithm_order(stats, order)
    header = ["", *[md(a.label) for a in algos]]
    csv_header = ["stat"]
    for a in algos:
        csv_header += [a.label, f"{a.label} ({reference.name})"]
    rows, csv_rows = [], []
    for stat in SINGLE_STATS:
        cells = [stat if stat != "SR" else "SR (%)"]
        crow: list[Any] = [stat]
        for a in algos:
            v = stats[a].value(stat)
            b = reference.value(exp, a, stat)
            text = _fmt_stat(stat, v) + (f" ({_fmt_stat(stat, b)})" if b is not None else "")
            cells.append(text + _mark(comparison, exp, a, stat))
            crow += [v, b]
        rows.append(cells)
        csv_rows.append(crow)
    cap = f"{md(exp.problem.label)}: {_settings_text([exp], stats.values())}. "
    cap += f"SR: share of runs with f - f* <= {threshold:g}. {_STD_NOTE}"
    if (ref := reference.caption(exp)) is not None:
        cap += f" {ref}"
    cap += _tests_caption(comparison, 1, summary=False)
    title = f"Fitness: {md(exp.problem.label)}"
    return Table(slug, title, cap, header, rows, csv_header, csv_rows)


def report_rows(problem: Any, x: Sequence[float]) -> list[tuple[str, str, str, list[tuple]]]:
    """The blocks ``(name, title, caption, [(key, label, value), ...])`` that ``problem``
    reports for a best solution ``x`` (:meth:`fofly.envs.base.Problem.report_rows`), as
    strings and floats; the strings are the problem's own Markdown (not escaped)."""
    blocks = problem.report_rows(np.asarray(x, dtype=np.float64))
    return [
        (str(n), str(t), str(c), [(str(k), str(lb), float(v)) for k, lb, v in rows])
        for n, t, c, rows in blocks
    ]


def _solution_tables(
    slug: str,
    exp: Experiment,
    stats: dict[AlgorithmSpec, Stats],
    order: Sequence[str] | None,
    reference: Reference,
) -> list[Table]:
    algos = algorithm_order(stats, order)
    problem = exp.problem.make()
    names = [a.label for a in algos]
    blocks = {a: report_rows(problem, stats[a].best_run.best_x) for a in algos}
    csv_head = ["entry"]
    for n in names:
        csv_head += [n, f"{n} ({reference.name})"]
    tables = []
    for i, (name, title, caption, rows) in enumerate(blocks[algos[0]]):
        values = {a: {k: v for k, _, v in blocks[a][i][3]} for a in algos}
        md_rows, csv_rows = [], []
        for key, label, _ in rows:
            cells, crow = [label], [key]
            for a in algos:
                v = values[a].get(key)
                b = reference.entry(exp, a, name, key)
                cells.append(fmt(v) + (f" ({fmt(b)})" if b is not None else ""))
                crow += [v, b]
            md_rows.append(cells)
            csv_rows.append(crow)
        if i == 0:
            cells, crow = ["fitness"], ["fitness"]
            for a in algos:
                run = stats[a].best_run
                cells.append(fmt(run.best_f) + f" (seed {run.seed})")
                crow += [run.best_f, None]
            md_rows.append(cells)
            csv_rows.append(crow)
            caption += " (its seed in the last row)."
        tables.append(
            Table(
                f"{slug}_{_slug(name)}",
                f"{title}: {md(exp.problem.label)}",
                caption,
                ["", *map(md, names)],
                md_rows,
                csv_head,
                csv_rows,
            )
        )
    return tables


def _alt(text: str) -> str:
    """``text`` for an image's alt text: escaped, and its brackets too unless balanced."""
    s, depth = md(text), 0
    for c in s:
        depth += {"[": 1, "]": -1}.get(c, 0)
        if depth < 0:
            break
    return s if depth == 0 else s.replace("[", "\\[").replace("]", "\\]")


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text.lower()).strip("_")


def _settings_slug(e: Experiment, extra: str = "") -> str:
    kw = {k: v for k, v in e.problem.kwargs.items() if k != "dim"}
    dim = e.problem.kwargs.get("dim")
    parts = [f"d{dim}"] if dim is not None else []
    parts += (
        [f"e{e.max_evals}"] if e.max_evals is not None else [f"m{e.pop_size}", f"t{e.max_iter}"]
    )
    parts += [_slug(f"{k}{v}") for k, v in sorted(kw.items())]
    return "_".join(([extra] if extra else []) + parts)


def _settings_key(e: Experiment) -> tuple:
    kw = tuple(sorted((k, repr(v)) for k, v in e.problem.kwargs.items()))
    return (e.budget_key, kw)


def build_sections(
    records: Iterable[RunRecord] | Tally,
    threshold: float = DEFAULT_SR_THRESHOLD,
    *,
    reference: Reference | None = None,
    order: Sequence[str] | None = None,
    statistics: bool = False,
    compare_to: str | AlgorithmSpec | None = None,
    alpha: float = DEFAULT_ALPHA,
) -> list[Section]:
    """The report's sections: one per (multi-problem kind, setting), then one per single
    problem, each with its tables and convergence panels.

    ``statistics``: add the rank-sum marks beside each Mean (and W/T/L and Friedman rank
    rows to the function tables) against ``compare_to`` (an algorithm spec such as
    ``"foa"`` or ``"hmfoa:vector=true"``; default: each table's first column) at level
    ``alpha`` (:mod:`fofly.bench.compare`).  A table without runs of ``compare_to`` gets
    no marks.  ``records`` may be a :class:`~fofly.bench.tally.Tally` (a streamed report).
    """
    threshold = check_real("threshold", threshold, finite=False, expected="a number")
    reference = reference or _NONE
    ref_spec = _compare_spec(compare_to)
    if statistics:
        alpha = check_real("alpha", alpha, positive=True, maximum=1.0)
    if isinstance(records, Tally):
        stats = records.stats(threshold)
    else:
        groups = group_records(records)
        stats = {e: {a: summarize(r, threshold) for a, r in g.items()} for e, g in groups.items()}
    multi: dict[tuple[str, tuple], list[Experiment]] = {}
    single: list[Experiment] = []
    for e in stats:
        kind = e.problem.kind
        if kind in MULTI_KINDS:
            multi.setdefault((kind, _settings_key(e)), []).append(e)
        else:
            single.append(e)

    def unshifted(e: Experiment, a: AlgorithmSpec, stat: str) -> float | None:
        dim = e.problem.kwargs.get("dim")
        for u in stats:
            if (
                u.problem.kind == "function"
                and u.problem.meta.family == e.problem.meta.family
                and u.problem.kwargs == ({"dim": dim} if dim is not None else {})
                and u.budget_key == e.budget_key
                and a in stats[u]
            ):
                return stats[u][a].value(stat)
        return None

    sections: list[Section] = []
    kinds = {k: i for i, k in enumerate(MULTI_KINDS)}
    for kind, key in sorted(multi, key=lambda k: (kinds[k[0]], k[1])):
        exps = sorted(multi[kind, key], key=lambda e: (e.problem.meta.order, e.problem.label))
        title = SECTION_TITLES[kind]
        slug = _settings_slug(exps[0], _slug(kind if kind != "function" else "functions"))
        sec_stats = {e: stats[e] for e in exps}
        algos = algorithm_order((a for e in exps for a in stats[e]), order)
        comparison = _comparison(sec_stats, algos, ref_spec, alpha) if statistics else None
        t = _function_table(
            slug,
            title,
            exps,
            stats,
            order,
            reference,
            unshifted if kind == "shifted" else None,
            threshold,
            comparison,
        )
        panels = [
            (reference.problem_label(e) or e.problem.meta.name, _ordered(stats[e], order))
            for e in exps
        ]
        if kind == "function":
            panels = [
                (f"{lb} {e.problem.meta.name}" if lb != e.problem.meta.name else lb, p)
                for e, (lb, p) in zip(exps, panels, strict=True)
            ]
        labels = {e: reference.problem_label(e) or e.problem.meta.name for e in exps}
        sections.append(
            Section(slug, title, kind, [t], panels, sec_stats, comparison, algos, labels)
        )
    for e in sorted(single, key=lambda e: (e.problem.label, e.budget_key)):
        slug = _settings_slug(e, _slug(e.problem.name))
        algos = algorithm_order(stats[e], order)
        comparison = _comparison({e: stats[e]}, algos, ref_spec, alpha) if statistics else None
        tables = [_single_table(slug, e, stats[e], order, reference, threshold, comparison)]
        tables += _solution_tables(slug, e, stats[e], order, reference)
        sections.append(
            Section(
                slug,
                e.problem.label,
                e.problem.kind,
                tables,
                [(e.problem.label, _ordered(stats[e], order))],
                {e: stats[e]},
                comparison,
                algos,
                {e: e.problem.label},
            )
        )
    return sections


def _compare_spec(compare_to: str | AlgorithmSpec | None) -> AlgorithmSpec | None:
    if compare_to is None or isinstance(compare_to, AlgorithmSpec):
        return compare_to
    if not isinstance(compare_to, str):
        raise ArgumentTypeError(
            f"compare_to must be an algorithm spec string, got {type(compare_to).__name__}"
        )
    try:
        name, hyper = parse_spec(compare_to)
    except GridError as exc:
        raise ArgumentValueError(f"compare_to: {exc}") from None
    return AlgorithmSpec(name.lower(), hyper)


def _comparison(
    stats: dict[Experiment, dict[AlgorithmSpec, Stats]],
    algos: Sequence[AlgorithmSpec],
    ref: AlgorithmSpec | None,
    alpha: float,
) -> Comparison | None:
    ref = ref if ref is not None else (algos[0] if algos else None)
    if ref is None or ref not in algos:
        return None
    return compare(stats, ref, alpha, algos)


def _ordered(stats: dict[AlgorithmSpec, Stats], order: Sequence[str] | None) -> list[Stats]:
    return [stats[a] for a in algorithm_order(stats, order)]


def require_runs(records: Iterable[RunRecord]) -> list[RunRecord]:
    """The records as a list; ``ResultsError`` when there are none to report on."""
    records = list(records)
    if not records:
        raise ResultsError("the results hold no runs: nothing to report")
    return records


def ert_table(section: Section, targets: Sequence[float] = DEFAULT_ERT_TARGETS) -> Table:
    """The ERT (expected running time, in evaluations) of every algorithm of ``section`` on
    each of its problems to each precision target ``Δf`` (:func:`fofly.bench.anytime.ert`)."""
    algos = section.algorithms or algorithm_order(a for m in section.stats.values() for a in m)
    header = ["Problem", "Δf", *[md(a.label) for a in algos]]
    csv_header = ["problem", "label", "target"]
    for a in algos:
        csv_header += [f"{a.label} ERT", f"{a.label} successes", f"{a.label} runs"]
    rows, csv_rows = [], []
    for e, by_algo in section.stats.items():
        table = {a: erts(s.runs, targets) for a, s in by_algo.items() if a in algos}
        for i, t in enumerate(targets):
            cells = [md(section.label(e)) if i == 0 else "", f"{t:.0e}"]
            crow: list[Any] = [e.problem.meta.name, section.label(e), float(t)]
            for a in algos:
                if a not in table:
                    cells.append("—")
                    crow += [None, None, None]
                    continue
                r = table[a][i]
                value = "∞" if math.isinf(r.value) else fmt(r.value)
                cells.append(f"{value} ({r.successes}/{r.runs})")
                crow += [r.value, r.successes, r.runs]
            rows.append(cells)
            csv_rows.append(crow)
    cap = (
        "ERT: the evaluations of all runs until each reached f - f* <= Δf (a run that never "
        "did: all its evaluations), divided by the number of runs that reached it (in "
        "brackets, of all runs); ∞ when none did. Evaluations at each iteration are the "
        "run's nfev shared evenly over its recorded iterations."
    )
    return Table(
        f"{section.slug}_ert",
        f"ERT: {md(section.title)}",
        cap,
        header,
        rows,
        csv_header,
        csv_rows,
    )


def write_report(
    records: Iterable[RunRecord] | Tally,
    out_dir: str | os.PathLike[str],
    *,
    threshold: float = DEFAULT_SR_THRESHOLD,
    figures: bool = True,
    floor: float = DEFAULT_FLOOR,
    bands: bool = False,
    reference: Reference | None = None,
    order: Sequence[str] | None = None,
    statistics: bool = True,
    compare_to: str | AlgorithmSpec | None = None,
    alpha: float = DEFAULT_ALPHA,
    ert_targets: Sequence[float] = DEFAULT_ERT_TARGETS,
) -> list[Path]:
    """Write ``report.md``, one CSV per table and one PNG per section into ``out_dir``.

    ``bands``: the figures show the median and the interquartile band instead of the mean;
    ``reference``: published values to show beside; ``order``: algorithm names in the
    order their columns come first.  ``statistics`` (default on): the rank-sum marks
    against ``compare_to`` at level ``alpha`` (see :func:`build_sections`), per section
    ``<slug>_tests.csv`` (every test: U, p, Holm's p, mark) and ``<slug>_ranks.csv`` (W/T/L,
    Friedman rank and test), an ERT table at ``ert_targets`` (``<slug>_ert.csv``) and,
    with ``figures``, an ECDF figure (``<slug>_ecdf.png``).
    """
    if not isinstance(records, Tally):
        records = require_runs(records)
    elif not len(records):
        raise ResultsError("the results hold no runs: nothing to report")
    sections = build_sections(
        records,
        threshold,
        reference=reference,
        order=order,
        statistics=statistics,
        compare_to=compare_to,
        alpha=alpha,
    )
    if statistics and compare_to is not None and all(s.comparison is None for s in sections):
        known = sorted({a.label for s in sections for a in s.algorithms})
        raise ArgumentValueError(
            f"compare_to {compare_to!r} has no runs in these results (algorithms: "
            f"{', '.join(known)})"
        )
    if statistics:
        targets = [check_real("ert_targets", t, positive=True) for t in ert_targets]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    md = ["# fofly benchmark report", ""]
    md.append(f"{len(records)} runs. Values: final best fitness of each run.")
    if isinstance(records, Tally) and figures and records.sampled():
        md.append(
            f"Figures: the curves of at most {records.sample_runs} runs per algorithm and "
            f"problem (the lowest seeds), at at most {records.curve_points} iterations each."
        )
    md.append("")

    def put(name: str, text: str) -> Path:
        p = out / name
        with atomic_write(p) as fh:
            fh.write(text)
        written.append(p)
        return p

    for sec in sections:
        md += [f"## {escape.md(sec.title)}", ""]
        for t in sec.tables:
            md.append(t.markdown())
            p = put(f"{t.slug}.csv", t.csv())
            md.append(f"CSV: [{p.name}]({p.name})")
            md.append("")
        if sec.comparison is not None:
            label = sec.label
            a = put(f"{sec.slug}_tests.csv", sec.comparison.tests_csv(label))
            b = put(f"{sec.slug}_ranks.csv", sec.comparison.ranks_csv(sec.algorithms))
            md += [f"Rank-sum tests: [{a.name}]({a.name}); W/T/L and ranks: [{b.name}]({b.name})"]
            md.append("")
        if figures:
            p = plot_convergence(
                sec.panels, out / f"{sec.slug}.png", floor=floor, title=sec.title, bands=bands
            )
            written.append(p)
            md += [f"![convergence: {_alt(sec.title)}]({p.name})", ""]
        if statistics:
            t = ert_table(sec, targets)
            md.append(t.markdown())
            p = put(f"{t.slug}.csv", t.csv())
            md += [f"CSV: [{p.name}]({p.name})", ""]
            if figures:
                p = plot_ecdf(sec.panels, out / f"{sec.slug}_ecdf.png", title=sec.title)
                written.append(p)
                md += [f"![ECDF: {_alt(sec.title)}]({p.name})", ""]
    p = out / "report.md"
    with atomic_write(p) as fh:
        fh.write("\n".join(md).rstrip() + "\n")
    written.insert(0, p)
    return written
