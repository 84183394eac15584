"""Cell kinds of a study, by the name a spec's ``task`` field gives."""

from armpa_opt.studies.tasks import (  # noqa: F401  (registration)
    loop,
    mission,
    motion,
    multimodal,
    probe,
)
from armpa_opt.studies.tasks.base import TASKS, CellInput, StudyTask

__all__ = ["TASKS", "CellInput", "StudyTask"]
