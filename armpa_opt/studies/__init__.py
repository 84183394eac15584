"""Comparison studies: spec files, a resumable SQLite store, local and Dask runners, reports.

A study (``studies/NAME.toml``) is a task kind × a grid of factors × seeded
replicates; :func:`run_study` runs its missing cells into a :class:`Store`;
:func:`write_report` turns a store into the study's Markdown page and figures.
"""

from armpa_opt.studies.runner import EXECUTORS, RunSummary, plan_cells, run_study
from armpa_opt.studies.spec import Cell, StudySpec, expand_cells, find_spec, load_spec
from armpa_opt.studies.store import Store, StoreBusyError

__all__ = [
    "EXECUTORS",
    "Cell",
    "RunSummary",
    "Store",
    "StoreBusyError",
    "StudySpec",
    "expand_cells",
    "find_spec",
    "load_spec",
    "plan_cells",
    "run_study",
]
