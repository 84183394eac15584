"""The gap table: every mission heuristic against proven optima.

Two groups of instances, each solved once per solver with the book settings
(population 70, 100 iterations) and seed = instance index:

* the binding-budget corpus (:mod:`armpa_opt.mission.corpus`), by budget group;
* the built-in orienteering benchmarks (Tsiligirides 1-3, Chao diamond and
  square) at every budget with a known optimum.

The relative gap of a run is ``(optimum - W_R) / optimum``. The command writes
the Markdown tables into the page between the ``<!-- gaptable:start -->`` and
``<!-- gaptable:end -->`` markers (or prints them without ``--write``)::

    python -m armpa_opt.mission.gaptable --write docs/mission.md

``--solvers de-ls,pso-ls`` measures only those rows (with ``--write`` the page's
other rows are kept); ``--quick`` measures the corpus only and prints one line
per solver, a check that takes about a minute.
"""

from __future__ import annotations

import argparse
import re
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from armpa_opt.mission.corpus import DEFAULT_CORPUS, GROUPS, load_corpus
from armpa_opt.mission.io import builtin_optima, builtin_orienteering, load_orienteering
from armpa_opt.mission.network import OperationNetwork
from armpa_opt.mission.solvers import get_solver

SOLVERS = ("de", "pso", "bbo", "de-ls", "pso-ls", "bbo-ls", "nsga2", "nsga3", "cpsat-anytime")
"""Solvers of the table, in row order."""

VARIANTS = {"de (trial only)": ("de", {"mutant_selection": False})}
"""Extra rows: a label and the solver with settings."""

BENCHMARKS = (
    "tsiligirides_1",
    "tsiligirides_2",
    "tsiligirides_3",
    "chao_diamond_64",
    "chao_square_66",
)
"""Built-in orienteering sets of the second table."""

START, END = "<!-- gaptable:start -->", "<!-- gaptable:end -->"


@dataclass(frozen=True)
class Instance:
    """One instance of a table: a label, its group, the network and the optimum."""

    name: str
    group: str
    network: Callable[[], OperationNetwork]
    optimum: float


@dataclass(frozen=True)
class Run:
    """One solve: the relative gap, CPU seconds and cost evaluations."""

    instance: str
    group: str
    gap: float
    cpu: float
    evaluations: int


def corpus_instances(path: str | Path = DEFAULT_CORPUS) -> list[Instance]:
    """The binding-budget corpus as table instances."""
    return [Instance(c.name, c.group, c.network, c.optimum) for c in load_corpus(path)]


def benchmark_instances(names: Sequence[str] = BENCHMARKS) -> list[Instance]:
    """Every budget of the built-in sets with a known optimum."""
    out = []
    for name in names:
        path = builtin_orienteering(name)
        for budget, best in builtin_optima(name).items():

            def make(path=path, budget=budget) -> OperationNetwork:
                return load_orienteering(path, budget=budget)

            out.append(Instance(f"{name}@{budget:g}", name, make, best))
    return out


def measure(
    solver: str,
    instances: Sequence[Instance],
    settings: dict | None = None,
) -> list[Run]:
    """Solve every instance once (seed = index) and record gap, CPU and evaluations."""
    runs = []
    for i, inst in enumerate(instances):
        res = get_solver(solver, **(settings or {})).solve(inst.network(), seed=i)
        w = res.objective if res.status.has_solution else 0.0
        runs.append(
            Run(
                inst.name,
                inst.group,
                (inst.optimum - w) / inst.optimum,
                res.stats.cpu_time,
                res.stats.evaluations,
            )
        )
    return runs


def summary(runs: Sequence[Run]) -> tuple[float, float, float]:
    """Mean gap, worst gap and mean CPU seconds of some runs."""
    gaps = [r.gap for r in runs]
    return statistics.fmean(gaps), max(gaps), statistics.fmean(r.cpu for r in runs)


def _cell(runs: Sequence[Run]) -> str:
    mean, worst, _ = summary(runs)
    return f"{100 * mean:.2f} / {100 * worst:.1f}"


def entries(names: Sequence[str] | None = None) -> list[tuple[str, str, dict]]:
    """Rows to measure as ``(label, solver, settings)``: all, or those labelled ``names``.

    Raises:
        SystemExit: For a label that is not a row of the table.
    """
    every = [(s, s, {}) for s in SOLVERS] + [(k, s, c) for k, (s, c) in VARIANTS.items()]
    if names is None:
        return every
    labels = [e[0] for e in every]
    unknown = [n for n in names if n not in labels]
    if unknown:
        raise SystemExit(f"unknown solver row(s) {', '.join(unknown)}; rows: {', '.join(labels)}")
    return [e for e in every if e[0] in names]


def _rows(
    corpus: list[Instance],
    bench: list[Instance],
    chosen: list[tuple[str, str, dict]],
    progress: bool,
) -> list[tuple]:
    rows = []
    for label, solver, settings in chosen:
        c_runs = measure(solver, corpus, settings)
        b_runs = measure(solver, bench, settings) if bench else []
        rows.append((label, c_runs, b_runs))
        if progress:
            mean, worst, cpu = summary(c_runs)
            line = f"{label}: corpus {_cell(c_runs)} % (CPU {cpu:.3f} s)"
            if b_runs:
                line += f", benchmarks {_cell(b_runs)}"
            print(line, flush=True)
    return rows


def tables(rows: list[tuple], corpus: list[Instance], bench: list[Instance]) -> str:
    """The Markdown of both tables."""
    n_nets = len({i.name.split("-b")[0] for i in corpus})
    head = "| solver | " + " | ".join(GROUPS) + " | all | CPU (s) | evaluations |"
    out = [
        f"Binding-budget corpus ({len(corpus)} instances on {n_nets} networks): "
        "gap to the proven optimum in %, mean / worst.",
        "",
        head,
        "|" + "---|" * (len(GROUPS) + 4),
    ]
    for label, c_runs, _ in rows:
        cells = [_cell([r for r in c_runs if r.group == g]) for g in GROUPS]
        _, _, cpu = summary(c_runs)
        evals = statistics.fmean(r.evaluations for r in c_runs)
        out.append(
            f"| {label} | " + " | ".join(cells) + f" | **{_cell(c_runs)}** | {cpu:.3f} | "
            f"{evals:,.0f} |"
        )
    sets = sorted({i.group for i in bench}, key=BENCHMARKS.index)
    counts = {s: sum(i.group == s for i in bench) for s in sets}
    out += [
        "",
        "Orienteering benchmarks (every budget with a known optimum): score in % of the "
        "optimum, mean / worst.",
        "",
        "| solver | " + " | ".join(f"{s} ({counts[s]})" for s in sets) + " | CPU (s) |",
        "|" + "---|" * (len(sets) + 2),
    ]
    for label, _, b_runs in rows:
        cells = []
        for s in sets:
            rs = [r for r in b_runs if r.group == s]
            mean, worst, _ = summary(rs)
            cells.append(f"{100 * (1 - mean):.1f} / {100 * (1 - worst):.1f}")
        _, _, cpu = summary(b_runs)
        out.append(f"| {label} | " + " | ".join(cells) + f" | {cpu:.3f} |")
    return "\n".join(out)


def merge(old: str, new: str) -> str:
    """``new`` table text with the rows it lacks taken from ``old``, in table order.

    Both are the text of :func:`tables`; a row is a line ``| label | ...`` under a
    ``| solver |`` header. Rows of ``new`` replace the rows of ``old`` with the same
    label in the same table; everything else is taken from ``new``.
    """

    def label(line: str) -> str | None:
        if not line.startswith("| ") or line.startswith("| solver |"):
            return None
        return line.split("|")[1].strip()

    def rows(text: str) -> list[dict[str, str]]:
        tabs: list[dict[str, str]] = []
        for line in text.splitlines():
            if line.startswith("| solver |"):
                tabs.append({})
            elif (lab := label(line)) is not None and tabs:
                tabs[-1][lab] = line
        return tabs

    old_rows, new_rows = rows(old), rows(new)
    if len(old_rows) != len(new_rows):
        raise SystemExit("the page's gap tables have another layout; regenerate them in full")
    order = [e[0] for e in entries()]
    out: list[str] = []
    table, emitted = -1, False
    for line in new.splitlines():
        if line.startswith("| solver |"):
            table, emitted = table + 1, False
        if label(line) is None:
            out.append(line)
        elif not emitted:
            merged = {**old_rows[table], **new_rows[table]}
            out += [merged[lab] for lab in order if lab in merged]
            emitted = True
    return "\n".join(out)


def read_block(page: Path) -> str:
    """The text between the markers of ``page``."""
    src = page.read_text()
    m = re.search(re.escape(START) + r"\n(.*?)\n?" + re.escape(END), src, re.S)
    if m is None:
        raise SystemExit(f"{page}: no {START} ... {END} block")
    return m.group(1)


def write_into(page: Path, text: str) -> None:
    """Replace the marked block of ``page`` by ``text``."""
    src = page.read_text()
    pattern = re.compile(re.escape(START) + r".*?" + re.escape(END), re.S)
    if not pattern.search(src):
        raise SystemExit(f"{page}: no {START} ... {END} block")
    page.write_text(pattern.sub(lambda _: f"{START}\n{text}\n{END}", src))


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", type=Path, default=DEFAULT_CORPUS, help="corpus JSON file")
    ap.add_argument("--write", type=Path, help="page whose marked block receives the tables")
    ap.add_argument(
        "--solvers",
        help="comma-separated rows to measure (default: all); with --write the other "
        "rows of the page are kept",
    )
    ap.add_argument(
        "--quick",
        action="store_true",
        help="corpus only, one summary line per solver (a check, not the page's table)",
    )
    args = ap.parse_args(argv)
    names = None if args.solvers is None else [n.strip() for n in args.solvers.split(",")]
    chosen = entries(names)
    corpus = corpus_instances(args.corpus)
    if args.quick:
        if args.write is not None:
            raise SystemExit("--quick measures the corpus only and cannot --write the page")
        _rows(corpus, [], chosen, progress=True)
        return
    bench = benchmark_instances()
    text = tables(_rows(corpus, bench, chosen, progress=args.write is not None), corpus, bench)
    if args.write is None:
        print(text)
        return
    if names is not None:
        text = merge(read_block(args.write), text)
    write_into(args.write, text)
    print(f"wrote the gap tables into {args.write}")


if __name__ == "__main__":
    main()
