"""Cell kinds of a study, by the name a spec's ``task`` field gives."""

from armpa_opt.studies.tasks import loop, mission, motion, probe  # noqa: F401  (registration)
from armpa_opt.studies.tasks.base import TASKS, CellInput, Task

__all__ = ["TASKS", "CellInput", "Task"]
