"""``armpa study``: run comparison studies into a store, and report and export them."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from armpa_opt.cli.common import (
    JsonOpt,
    choice_enum,
    command_group,
    is_terminal,
    print_json,
    value_of,
)
from armpa_opt.core.errors import ConfigError

app = command_group("Comparison studies: run a spec into a SQLite store, report, export.")

Executor = choice_enum("Executor", ["local", "dask"])
ExportFormat = choice_enum("ExportFormat", ["csv", "parquet"])

SpecArg = Annotated[str, typer.Argument(help="Study spec: studies/NAME.toml or NAME.")]
QuickOpt = Annotated[
    bool, typer.Option("--quick", help="The spec's small [quick] version (tests, quick looks).")
]
StoreOpt = Annotated[Path, typer.Option("--store", help="SQLite store.")]
AllowMixedOpt = Annotated[
    bool, typer.Option("--allow-mixed", help="Report cells computed by different code versions "
                       "together (the page says so).")
]
StrictOpt = Annotated[
    bool, typer.Option("--strict", help="Fail on a claim of the book a store does not "
                       "reproduce and its spec does not explain.")
]


def default_store(name: str, quick: bool) -> Path:
    """Where a run writes when no --store is given: ``armpa-out/studies/NAME[.quick].sqlite``."""
    folder = Path("armpa-out") / "studies"
    folder.mkdir(parents=True, exist_ok=True)
    return folder / f"{name}{'.quick' if quick else ''}.sqlite"


def parse_only(items: list[str] | None) -> dict[str, list[str]] | None:
    """``["pair=de:de,pso:pso", ...]`` as ``{"pair": ["de:de", "pso:pso"]}``."""
    if not items:
        return None
    out: dict[str, list[str]] = {}
    for item in items:
        name, sep, levels = item.partition("=")
        if not sep or not name.strip() or not levels.strip():
            raise ConfigError("--only", f"expected FACTOR=LEVEL[,LEVEL...], got {item!r}")
        out.setdefault(name.strip(), []).extend(v.strip() for v in levels.split(","))
    return out


class RichProgress:
    """Cells done / failed / running, elapsed and ETA, on a terminal."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.progress = None
        self.task = None

    def start(self, total: int, todo: int) -> None:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.progress = Progress(TextColumn("{task.description}"), BarColumn(),
                                 MofNCompleteColumn(), TimeElapsedColumn(),
                                 TextColumn("ETA"), TimeRemainingColumn(), transient=False)
        self.task = self.progress.add_task(self.name, total=todo)
        self.progress.start()

    def update(self, *, done: int, failed: int, running: int) -> None:
        if self.progress is None:
            return
        self.progress.update(self.task, completed=done, description=(
            f"{self.name}: done {done - failed}, failed {failed}, running {running}"))

    def stop(self) -> None:
        if self.progress is not None:
            self.progress.stop()
            self.progress = None


@app.command()
def run(
    spec_file: SpecArg,
    workers: Annotated[int, typer.Option("--workers", "-w", help="Worker processes.")] = 1,
    executor: Annotated[
        Executor, typer.Option("--executor", help="local: a process pool; dask: dask.distributed.")
    ] = "local",  # type: ignore[assignment]
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="Address of a running dask scheduler.")
    ] = None,
    store: Annotated[
        Path | None, typer.Option("--store", help="SQLite store (default: "
                                  "armpa-out/studies/NAME.sqlite).")
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Run the cells missing from the store.")
    ] = False,
    force: Annotated[
        bool, typer.Option("--force", help="Re-run every cell (also over another spec version).")
    ] = False,
    retry_errors: Annotated[
        bool, typer.Option("--retry-errors", help="With --resume, re-run failed cells too.")
    ] = False,
    limit: Annotated[
        int | None, typer.Option("--limit", help="Run only the first N cells.")
    ] = None,
    only: Annotated[
        list[str] | None,
        typer.Option("--only", help="Only the cells at these levels: FACTOR=LEVEL[,LEVEL...] "
                     "(repeatable); the rows are those of a full run."),
    ] = None,
    quick: QuickOpt = False,
    json: JsonOpt = False,
) -> None:
    """Run a study's missing cells; each row is committed as its cell finishes."""
    from armpa_opt.studies import load_spec, run_study

    spec = load_spec(spec_file, quick=quick)
    if retry_errors and not resume:
        raise ConfigError("--retry-errors", "only with --resume")
    path = store if store is not None else default_store(spec.name, quick)
    progress = RichProgress(spec.name) if is_terminal() and not json else None
    summary = run_study(spec, path, workers=workers, executor=value_of(executor),
                        scheduler=scheduler, resume=resume, force=force,
                        retry_errors=retry_errors, limit=limit, only=parse_only(only),
                        quick=quick, progress=progress)
    facts = {"study": spec.name, "store": str(path), "cells": summary.total,
             "skipped": summary.skipped, "run": summary.run, "failed": summary.failed,
             "lost": summary.lost, "wall_time": summary.wall_time,
             "complete": summary.complete}
    if json:
        print_json(facts)
    elif summary.message:
        typer.echo(summary.message)
    else:
        typer.echo(f"{spec.name}: ran {summary.run} cells ({summary.failed} failed) in "
                   f"{summary.wall_time:.1f} s; {summary.skipped} already stored; store {path}")
    if summary.lost:
        from armpa_opt.cli.common import error

        error(f"{summary.lost} cells lost to worker crashes; run again with --resume")
        raise typer.Exit(1)


@app.command()
def status(
    store: StoreOpt,
    spec_file: Annotated[
        str | None, typer.Option("--spec", help="Count the cells still missing for this spec.")
    ] = None,
    quick: QuickOpt = False,
    json: JsonOpt = False,
) -> None:
    """Show a store's study, its cells done and failed, and its runs."""
    from armpa_opt.studies import Store, load_spec, plan_cells

    with Store.for_reading(store) as s:
        meta = s.meta()
        cells = s.cells()
        runs = s.runs()
        lease = s.conn.execute("SELECT host, pid, heartbeat FROM lease").fetchone()
    done = sum(c.status == "ok" for c in cells)
    failed = sum(c.status == "error" for c in cells)
    facts = {"study": meta.get("study"), "spec_hash": meta.get("spec_hash"),
             "quick": meta.get("quick") == "true", "created": meta.get("created"),
             "cells_stored": len(cells), "ok": done, "error": failed, "runs": runs,
             "writer": None if lease is None else
             {"host": lease[0], "pid": lease[1], "heartbeat_age": time.time() - lease[2]}}
    if spec_file is not None:
        spec = load_spec(spec_file, quick=quick)
        keys = {c.key for c in cells}
        planned = plan_cells(spec)
        facts["cells_total"] = len(planned)
        facts["missing"] = sum(c.key not in keys for c in planned)
        facts["spec_matches"] = spec.spec_hash() == meta.get("spec_hash")
    if json:
        print_json(facts)
        return
    typer.echo(f"study {facts['study']} (spec {facts['spec_hash']}"
               f"{', quick' if facts['quick'] else ''}): {len(cells)} cells stored, "
               f"{done} ok, {failed} failed")
    if "missing" in facts:
        typer.echo(f"  {facts['missing']} of {facts['cells_total']} cells missing"
                   + ("" if facts["spec_matches"] else " (store written by another spec version)"))
    for r in runs:
        typer.echo(f"  run {r['id']}: {r['started']} {r['status']}, {r['cells_run']} cells "
                   f"({r['cells_failed']} failed), {r['executor']} x {r['workers']} on "
                   f"{r['host']}, {r['wall_time'] or 0:.1f} s")
    if facts["writer"]:
        w = facts["writer"]
        typer.echo(f"  being written by pid {w['pid']} on {w['host']} "
                   f"(heartbeat {w['heartbeat_age']:.0f} s ago)")


@app.command()
def export(
    store: StoreOpt,
    out: Annotated[Path, typer.Option("--out", "-o", help="File to write.")],
    format: Annotated[
        ExportFormat, typer.Option("--format", help="csv, or parquet (needs pyarrow).")
    ] = "csv",  # type: ignore[assignment]
    json: JsonOpt = False,
) -> None:
    """Write every stored cell (factors, seed, status, metrics, times) as a table."""
    from armpa_opt.cli.common import check_out_path
    from armpa_opt.studies.report import export as export_store

    check_out_path(out)
    path, n = export_store(store, out, value_of(format))
    if json:
        print_json({"out": str(path), "rows": n})
        return
    typer.echo(f"wrote {path}: {n} rows")


@app.command()
def report(
    spec_file: SpecArg,
    store: StoreOpt,
    out: Annotated[
        Path | None, typer.Option("--out", "-o", help="Markdown page (default: "
                                  "docs/studies/NAME.md); figures go to NAME/ beside it.")
    ] = None,
    quick: QuickOpt = False,
    allow_mixed: AllowMixedOpt = False,
    strict: StrictOpt = False,
) -> None:
    """Write the study's Markdown tables and figures from a store."""
    from armpa_opt.cli.common import check_out_path
    from armpa_opt.studies import load_spec
    from armpa_opt.studies.report import write_report

    spec = load_spec(spec_file, quick=quick)
    page = out if out is not None else Path("docs") / "studies" / f"{spec.name}.md"
    check_out_path(page)
    written = write_report(spec, store, page, allow_mixed=allow_mixed, strict=strict)
    typer.echo(f"wrote {written}")


docs_app = command_group("The documentation pages generated from study stores.")


@docs_app.command("build")
def docs_build(
    root: Annotated[
        Path, typer.Option("--root", help="Project folder holding studies/ and docs/.")
    ] = Path("."),
    strict: StrictOpt = False,
    allow_mixed: AllowMixedOpt = False,
) -> None:
    """Regenerate every study page from the stores under docs/results/."""
    from armpa_opt.core.errors import InputError
    from armpa_opt.studies.pages import build_pages

    if not (root / "studies").is_dir():
        raise InputError(f"--root {root}: no studies/ folder here")
    for page in build_pages(root, strict=strict, allow_mixed=allow_mixed):
        typer.echo(f"wrote {page}")
