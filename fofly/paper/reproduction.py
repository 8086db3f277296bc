"""REPRODUCTION.md: the paper's Tables 3-6 and Figures 5-6 as measured, and what reproduces.

Generated from results files by ``fofly report RESULTS --reproduction REPRODUCTION.md``
(the figures go to ``docs/figures`` beside it unless ``--figures-dir`` says otherwise).
Everything in it is computed from the records, so the document is regenerated, never
edited by hand.  Its verdicts compare measured and published **means**:

* ``✓``: within a factor of 10 of the paper's value;
* ``≈0``: both at most 1e-12 (numerically zero, however many orders apart);
* ``✗``: anything else, with the ratio measured / paper (or both values when one is 0).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from .. import paper
from ..bench.grid import ALGORITHMS, AlgorithmSpec, display_name
from ..bench.plots import DEFAULT_FLOOR, plot_convergence
from ..bench.report import Section, build_sections, fmt, require_runs
from ..bench.results import RunRecord
from ..bench.stats import DEFAULT_SR_THRESHOLD, Stats
from ..envs.functions import FUNCTIONS

__all__ = ["FACTOR", "TINY", "verdict", "write_reproduction"]

#: Both values at most this: "numerically zero" (``≈0``).
TINY = 1e-12
#: Within this factor: reproduces (``✓``).
FACTOR = 10.0

_PAPER_ALGOS = ALGORITHMS[:6]
_FKEYS = {spec.key: name for name, spec in FUNCTIONS.items()}


def verdict(measured: float, published: float | None) -> tuple[str, str]:
    """(mark, detail) comparing a measured value with the paper's (see the module doc)."""
    if published is None:
        return "", ""
    if abs(measured) <= TINY and abs(published) <= TINY:
        return "≈0", f"{fmt(measured)} vs {fmt(published)}"
    if measured == 0 or published == 0:
        return "✗", f"{fmt(measured)} vs {fmt(published)}"
    r = measured / published
    mark = "✓" if 1 / FACTOR <= r <= FACTOR else "✗"
    return mark, f"×{r:.2g}" if 0.01 <= abs(r) < 1000 else f"×{r:.0e}"


def _direction(measured: float, published: float) -> str:
    return "lower" if measured < published else "higher"


class _Results:
    """Look-ups into the report's sections by problem and algorithm."""

    def __init__(self, sections: list[Section], records: list[RunRecord]) -> None:
        self.sections = sections
        self.paper_settings = (30, 60, 1000)
        self.finals: dict[tuple[str, str], list[float]] = {}
        for r in records:
            dim = r.problem["kwargs"].get("dim")
            plain = set(r.problem["kwargs"]) == {"dim"} and not r.hyper
            if plain and (dim, r.pop_size, r.max_iter) == self.paper_settings:
                name = r.problem["id"].split("/", 1)[-1].removesuffix("-v0")
                self.finals.setdefault((name, r.algorithm), []).append(r.best_f)

    def hits(self, fkey: str, algo: str) -> tuple[int, int, float | None]:
        """(runs ending at <= TINY, runs, median of the others) on the plain function."""
        f = sorted(self.finals.get((_FKEYS[fkey], algo), []))
        rest = [v for v in f if v > TINY]
        return len(f) - len(rest), len(f), rest[len(rest) // 2] if rest else None

    def _find(
        self, title: str, name: str, algo: str, hyper: dict[str, Any] | None = None
    ) -> Stats | None:
        for sec in self.sections:
            if sec.title != title:
                continue
            for exp, stats in sec.stats.items():
                dim = exp.problem.kwargs.get("dim")
                if (dim, exp.pop_size, exp.max_iter) != self.paper_settings:
                    continue
                if exp.problem.name == name and set(exp.problem.kwargs) == {"dim"}:
                    return stats.get(AlgorithmSpec(algo, hyper or {}))
        return None

    def plain(self, fkey: str, algo: str, hyper: dict[str, Any] | None = None) -> Stats | None:
        return self._find("Benchmark functions", _FKEYS[fkey], algo, hyper)

    def shifted(self, fkey: str, algo: str) -> Stats | None:
        return self._find("Shifted functions", f"Shifted{_FKEYS[fkey]}", algo)

    def ik(self, algo: str) -> Stats | None:
        for sec in self.sections:
            for exp, stats in sec.stats.items():
                if (exp.problem.name, exp.pop_size, exp.max_iter) == ("YuMiIK", 100, 1000) and (
                    not exp.problem.kwargs
                ):
                    return stats.get(AlgorithmSpec(algo))
        return None


def _verdict_table(res: _Results) -> tuple[list[str], dict[str, list[str]]]:
    header = ["", *[display_name(a) for a in _PAPER_ALGOS]]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    bad: dict[str, list[str]] = {}
    for fkey in paper.TABLE3:
        cells = [f"{fkey} {_FKEYS[fkey]}"]
        for a in _PAPER_ALGOS:
            s = res.plain(fkey, a)
            if s is None:
                cells.append("—")
                continue
            published = paper.TABLE3[fkey][display_name(a)]["Mean"]
            mark, detail = verdict(s.mean, published)
            cells.append(f"{mark} {detail}")
            if mark == "✗":
                where = f"{fkey} ({detail}, {_direction(s.mean, published)})"
                bad.setdefault(a, []).append(where)
        lines.append("| " + " | ".join(cells) + " |")
    cells = ["IK (Table 4)"]
    for a in _PAPER_ALGOS:
        s = res.ik(a)
        if s is None:
            cells.append("—")
            continue
        published = paper.TABLE4[display_name(a)]["Mean"]
        mark, detail = verdict(s.mean, published)
        cells.append(f"{mark} {detail}")
        if mark == "✗":
            bad.setdefault(a, []).append(f"IK ({detail}, {_direction(s.mean, published)})")
    lines.append("| " + " | ".join(cells) + " |")
    return lines, bad


def _origin_table(res: _Results) -> list[str]:
    algos = list(ALGORITHMS)
    header = ["Mean: plain → shifted", *[display_name(a) for a in algos]]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for fkey in paper.TABLE3:
        cells = [f"{fkey} {_FKEYS[fkey]}"]
        for a in algos:
            p, s = res.plain(fkey, a), res.shifted(fkey, a)
            cells.append("—" if p is None or s is None else f"{fmt(p.mean)} → {fmt(s.mean)}")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _worse_when_shifted(res: _Results, algo: str) -> list[str]:
    out = []
    for fkey in paper.TABLE3:
        p, s = res.plain(fkey, algo), res.shifted(fkey, algo)
        if p is not None and s is not None and s.mean > 1e-8 and s.mean > FACTOR * p.mean:
            out.append(fkey)
    return out


def _count(marks: Iterable[str]) -> dict[str, int]:
    out = {"✓": 0, "≈0": 0, "✗": 0}
    for m in marks:
        if m in out:
            out[m] += 1
    return out


_RAND3_SCALAR = (
    "fofly bench --preset paper -a hmfoa:rand3=scalar -o results/hmfoa-rand3-scalar.jsonl"
)


def _has_rand3_scalar(records: list[RunRecord]) -> bool:
    return any(r.algorithm == "hmfoa" and r.hyper == {"rand3": "scalar"} for r in records)


def _variant_commands(records: list[RunRecord]) -> list[str]:
    return [_RAND3_SCALAR] if _has_rand3_scalar(records) else []


def _results_files(records: list[RunRecord]) -> list[str]:
    files = ["results/paper.jsonl"]
    return [*files, "results/hmfoa-rand3-scalar.jsonl"] if _has_rand3_scalar(records) else files


def _rand3_account(res: _Results) -> list[str]:
    """HMFOA's two readings of rand3 (spec §7 [INTERP]), when both were run."""
    scalar = {"rand3": "scalar"}
    pairs = {
        k: (v, s)
        for k in paper.TABLE3
        if (v := res.plain(k, "hmfoa")) is not None
        and (s := res.plain(k, "hmfoa", scalar)) is not None
    }
    if not pairs:
        return []
    rows = ", ".join(
        f"{k} {fmt(v.mean)} → {fmt(s.mean)} (paper {fmt(paper.TABLE3[k]['HMFOA']['Mean'])})"
        for k, (v, s) in pairs.items()
    )
    ik_v, ik_s = res.ik("hmfoa"), None
    for sec in res.sections:
        for exp, stats in sec.stats.items():
            if (exp.problem.name, exp.pop_size, exp.max_iter) == ("YuMiIK", 100, 1000):
                ik_s = stats.get(AlgorithmSpec("hmfoa", scalar)) or ik_s
    ik = ""
    if ik_v is not None and ik_s is not None:
        ik = (
            f" On the IK problem: mean {fmt(ik_v.mean)} → {fmt(ik_s.mean)}, SR {ik_v.sr:.0f}% → "
            f"{ik_s.sr:.0f}% (paper {fmt(paper.TABLE4['HMFOA']['Mean'])}, "
            f"{paper.TABLE4['HMFOA']['SR_percent']}%)."
        )
    return [
        "**HMFOA's rand3: a D-vector or a scalar (spec §7 [INTERP]).** The paper lists rand3 "
        'with the scalar branch draws rand1, rand2, rand4 as "random variables on [0, 1]"; '
        'the spec reads it as a D-vector (fofly\'s default, `rand3="vector"`) and expects the '
        "two to behave alike. They do not. Mean, vector → scalar (`HMFOA[rand3=scalar]`): "
        f"{rows}.{ik} The scalar reading contracts the whole best point by one factor, "
        "keeping its direction, and reproduces the paper's f7 and f8 rows; the default stays "
        "the spec's until the original code settles it.",
        "",
    ]


def _account(res: _Results, bad: dict[str, list[str]], threshold: float) -> list[str]:
    out: list[str] = []
    marks = [
        verdict(s.mean, paper.TABLE3[k][display_name(a)]["Mean"])[0]
        for k in paper.TABLE3
        for a in _PAPER_ALGOS
        if (s := res.plain(k, a)) is not None
    ]
    c = _count(marks)
    if marks:
        out.append(
            f"**Table 3.** Of the {len(marks)} published means measured here, {c['✓']} are "
            f"within a factor of {FACTOR:g}, {c['≈0']} are numerically zero on both sides "
            f"and {c['✗']} differ by more (the IK row of Table 4 is listed too; lower is "
            "better):"
        )
        out.append("")
        for a in _PAPER_ALGOS:
            if a in bad:
                out.append(f"* {display_name(a)}: {', '.join(bad[a])}")
        out.append("")
    h = {k: s for k in paper.TABLE3 if (s := res.plain(k, "hmfoa")) is not None}
    if len(h) == len(paper.TABLE3):
        zeros = [k for k, s in h.items() if s.worst == 0.0]
        out.append(
            "**HMFOA's zeros are an origin artefact (spec §7, §10.1).** HMFOA ends at an exact "
            f"0 in every run on {', '.join(zeros) or 'no function'}; its f7 mean is "
            f"{fmt(h['f7'].mean)} (the float64 value of Ackley at 0 is 4.4e-16; the paper prints "
            "8.9e-16). Its `Pb_g ∘ rand3` move multiplies the best point by U(0, 1), a "
            "contraction towards the origin, which is exactly where seven of the eight "
            "Table 2 functions have their optimum; repeated contractions underflow to 0."
        )
        stalls = []
        for k in paper.TABLE3:
            hit, n, median = res.hits(k, "hmfoa")
            if n and hit < n and k != "f2":
                stalls.append(f"{k} {hit} of {n} (median of the others {fmt(median)})")
        if stalls:
            out[-1] += (
                " Where the contraction does not get there, HMFOA stalls; runs that end at "
                f"≤ {TINY:g}: {', '.join(stalls)}."
            )
        out.append("")
    out += _rand3_account(res)
    worse = {a: _worse_when_shifted(res, a) for a in ALGORITHMS}
    pairs = {
        a: sum(res.plain(k, a) is not None and res.shifted(k, a) is not None for k in paper.TABLE3)
        for a in ALGORITHMS
    }
    if any(pairs.values()):
        parts = [f"{display_name(a)} {len(worse[a])} of {n}" for a, n in pairs.items() if n]
        out.append(
            "**Moving the optimum off the origin** (`Shifted<Name>`, o_j ~ U(0.2 L_j, 0.2 U_j), "
            "the same o for every algorithm) makes the mean more than 10× worse (and above "
            f"1e-8) on: {'; '.join(parts)} functions. The table below gives every mean, plain "
            "→ shifted."
        )
        out.append("")
        out += _origin_table(res)
        out.append("")
    s2 = res.plain("f2", "hmfoa")
    if s2 is not None:
        ok = verdict(s2.mean, 0.0)[0] != "✗"
        out.append(
            "**Rosenbrock (f2, spec §10.2).** The paper reports HMFOA f2 = 0 in all 50 runs; "
            f"measured: Best {fmt(s2.best)}, Mean {fmt(s2.mean)}, Worst {fmt(s2.worst)} — "
            + (
                "this reproduces."
                if ok
                else "this does not reproduce. f2's optimum is at (1, …, 1), not at the origin, "
                "and f2(0) = 29 (D = 30): HMFOA's contraction finds the origin's valley, not "
                "the optimum."
            )
        )
        out.append("")
    recon = []
    for a in ("ae-lgms-foa", "ifoa", "sfoa"):
        ms = [
            verdict(s.mean, paper.TABLE3[k][display_name(a)]["Mean"])[0]
            for k in paper.TABLE3
            if (s := res.plain(k, a)) is not None
        ]
        if ms:
            cc = _count(ms)
            recon.append(f"{display_name(a)} {cc['✓'] + cc['≈0']} of {len(ms)}")
    same = [
        k
        for k in paper.TABLE3
        if (f := res.plain(k, "foa")) is not None
        and (q := res.plain(k, "sfoa")) is not None
        and f.n == q.n
        and _same_runs(f, q)
    ]
    if recon:
        twin = (
            f" With the [0, 10] zone SFOA only differs from FOA once an axis coordinate "
            f"crosses 0: on {', '.join(same)} it repeats FOA's numbers run for run."
            if same
            else ""
        )
        out.append(
            "**The [RECON] algorithms (spec §4-§6).** AE-LGMS-FOA, IFOA and SFOA are "
            "reconstructions: their original papers were not available, so their rules are "
            "best guesses from the names, the parameter lists and the paper's numbers. Table 3 "
            f"means matched (✓ or ≈0): {'; '.join(recon)}. The spec expects AE-LGMS-FOA to "
            "match within about 3×; IFOA and SFOA at their default step (h = 1) to drift "
            "like FOA, i.e. slower than the paper's IFOA and SFOA rows imply (those need "
            "about 2× and 3.5× FOA's drift, §10.5), so their misses are expected." + twin
        )
        out.append("")
    ik = {a: res.ik(a) for a in ALGORITHMS}
    if ik.get("hmfoa") is not None:
        hs: Stats = ik["hmfoa"]
        published = fmt(paper.TABLE4["HMFOA"]["Mean"])
        line = (
            f"**IK (Table 4).** HMFOA: mean {fmt(hs.mean)} (paper {published}), "
            f"SR {hs.sr:.0f}% at {threshold:g} (paper 94%)."
        )
        rest = [
            f"{display_name(a)} {fmt(s.mean)} ({fmt(paper.TABLE4[display_name(a)]['Mean'])}), "
            f"SR {s.sr:.0f}%"
            for a in _PAPER_ALGOS[:5]
            if (s := ik[a]) is not None
        ]
        if rest:
            line += " The others, mean (paper's) and SR: " + "; ".join(rest) + "."
        de = ik.get("scipy-de")
        if de is not None:
            line += f" scipy-DE: mean {fmt(de.mean)}, SR {de.sr:.0f}%."
        out.append(line)
        out.append("")
    if any(v is not None for v in ik.values()):
        out += _paper_ik_consistency()
    foa = ik.get("foa")
    theta2 = paper.TABLE5["FOA"][1]
    if foa is not None:
        out.append(
            "**The paper's own inconsistencies (spec §10.3-§10.4).** Table 3 prints IFOA's f1 "
            "Std equal to FOA's (1.432076e-6) and IFOA's f1 Worst equal to FOA's f1 Best "
            f"(1.411770e-4): copy errors, kept as printed. Table 5's FOA solution has θ2 = "
            f"{theta2:.4g} rad, which FOA with clipped S = 1/Dist > 0 cannot produce; "
            f"this FOA's best IK run has θ2 = {foa.best_run.best_x[1]:.4g} rad."
        )
        out.append("")
    return out


def _paper_ik_consistency() -> list[str]:
    """The paper's Table 5 solutions scored at its printed target, and the target's floor."""
    import numpy as np

    from .. import make

    problem = make("YuMiIK")
    R = np.array(paper.IK_TARGET)[:3, :3]
    U, _, Vt = np.linalg.svd(R)
    floor = float(np.abs(R - U @ Vt).sum())
    rows = ["| | " + " | ".join(paper.ALGORITHMS) + " |", "|" + " --- |" * 7]
    f5 = [float(problem.evaluate(np.array(paper.TABLE5[a]))) for a in paper.ALGORITHMS]
    rows.append("| f of the Table 5 solution | " + " | ".join(fmt(v) for v in f5) + " |")
    rows.append(
        "| Table 4 Best | "
        + " | ".join(fmt(paper.TABLE4[a]["Best"]) for a in paper.ALGORITHMS)
        + " |"
    )
    rows.append(
        "| Table 4 Worst | "
        + " | ".join(fmt(paper.TABLE4[a]["Worst"]) for a in paper.ALGORITHMS)
        + " |"
    )
    pairs = list(zip(paper.ALGORITHMS, f5, strict=True))
    above = [a for a, v in pairs if v > 1.01 * paper.TABLE4[a]["Worst"]]
    best = [a for a, v in pairs if abs(v / paper.TABLE4[a]["Best"] - 1) <= 0.01]
    verdict_text = (
        f"Table 5 is titled the solution of each algorithm's best fitness; it matches "
        f"Table 4's Best within 1 % for {', '.join(best) or 'none'}, while for "
        f"{', '.join(above) or 'none'} it even lies above Table 4's Worst."
    )
    return [
        "**The paper's IK numbers, checked against each other.** Eq. 25 is printed to 10 "
        "decimals, so its rotation is orthonormal only to about 1e-10: the L1 distance "
        f"from R* to the nearest rotation is {floor:.3g}, a floor under any reachable "
        "fitness at the printed target (this code's best runs end near it). The paper's "
        "HMFOA Best of 4.8e-16 must have used the unrounded target; SR's 1e-9 leaves a "
        "margin of less than 10× above the floor. Scored here at the printed target, the "
        "paper's Table 5 solutions give:",
        "",
        *rows,
        "",
        verdict_text,
        "",
    ]


def _same_runs(a: Stats, b: Stats) -> bool:
    """Whether two algorithms' statistics come from run-for-run identical final values."""
    return (a.best, a.mean, a.worst, a.std) == (b.best, b.mean, b.worst, b.std)


def _timing(records: list[RunRecord]) -> list[str]:
    groups: dict[str, dict[str, float]] = {}
    for r in records:
        name = r.problem["id"].split("/", 1)[-1].removesuffix("-v0")
        kind = "IK" if "IK" in name else ("shifted" if name.startswith("Shifted") else "functions")
        groups.setdefault(kind, {}).setdefault(r.algorithm, 0.0)
        groups[kind][r.algorithm] += r.wall_s
    algos = [a for a in ALGORITHMS if any(a in g for g in groups.values())]
    algos += sorted({a for g in groups.values() for a in g} - set(algos))
    header = ["compute time (s)", *[display_name(a) for a in algos], "total"]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for kind, g in groups.items():
        cells = [kind, *[f"{g[a]:.1f}" if a in g else "—" for a in algos]]
        cells.append(f"{sum(g.values()):.1f}")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def write_reproduction(
    records: Iterable[RunRecord],
    path: str | os.PathLike[str],
    fig_dir: str | os.PathLike[str] | None = None,
    *,
    threshold: float = DEFAULT_SR_THRESHOLD,
    floor: float = DEFAULT_FLOOR,
) -> list[Path]:
    """Write the reproduction document and its figures; returns [document, *figures]."""
    records = require_runs(records)
    path = Path(path)
    figs = Path(fig_dir) if fig_dir is not None else path.parent / "docs" / "figures"
    sections = build_sections(records, threshold)
    res = _Results(sections, records)
    verdicts, bad = _verdict_table(res)
    n = len(records)
    md: list[Any] = [
        "# Reproducing Shi et al. (2020) with fofly",
        "",
        "Shi et al., *Hybrid Mutation Fruit Fly Optimization Algorithm for Solving the Inverse "
        "Kinematics of a Redundant Robot Manipulator*, Math. Probl. Eng. 2020: Tables 3-6 and "
        "Figures 5-6 as measured by this code, the paper's values in parentheses, with "
        "scipy's differential evolution (scipy-DE) added as a baseline and the benchmark "
        "functions also shifted off the origin.",
        "",
        f"This file is generated ({n} runs) — do not edit it by hand:",
        "",
        "```bash",
        "fofly bench --preset paper -o results/paper.jsonl        # Tables 3, 4 + shifted",
        *_variant_commands(records),
        f"fofly report {' '.join(_results_files(records))} --reproduction REPRODUCTION.md",
        "```",
        "",
        "Every run's seed is recorded; run k of every cell uses seed k (0-49), so any row can "
        "be rerun alone. Values are the final best fitness of each run; Std is the sample "
        "standard deviation (MATLAB's `std`); SR is the share of runs with f − f* ≤ "
        f"{threshold:g} (the paper's accuracy for IK, used here for the functions too).",
        "",
        "## At a glance: measured mean vs the paper's",
        "",
        "✓ within a factor of 10, ≈0 both at most 1e-12, ✗ otherwise (ratio measured/paper).",
        "",
        *verdicts,
        "",
    ]
    written: list[Path] = []
    for sec in sections:
        md += [f"## {sec.title}", ""]
        for t in sec.tables:
            md.append(t.markdown())
        number = "6" if any(e.problem.is_ik for e in sec.stats) else "5"
        caption = f"Figure {number} layout: {sec.title}"
        fig = plot_convergence(sec.panels, figs / f"{sec.slug}.png", floor=floor, title=caption)
        written.append(fig)
        rel = os.path.relpath(fig, path.parent).replace(os.sep, "/")
        md += [
            f"![{caption}]({rel})",
            "",
            f"*{caption}: log10 of the mean best-so-far fitness over the runs against the "
            "iteration (0 = after initialisation), one line per algorithm.*",
            "",
        ]
    md += ["## What reproduces and what does not", ""]
    md += _account(res, bad, threshold)
    md += [
        "## Compute time",
        "",
        "Sum over runs of each batched call's wall time divided by its runs, as recorded in the "
        "results (the elapsed time of a bench on N worker processes is about this total / N; "
        "`benchmarks/bench_presets.py` measures it).",
        "",
        *_timing(records),
        "",
    ]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(md).rstrip() + "\n")
    return [path, *written]
