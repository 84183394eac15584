"""The Synchron module: ARMPA's closed mission-motion loop (book chapter 7)."""

from armpa_opt.synchron.config import ArmpaConfig, build_mission, read_config
from armpa_opt.synchron.events import Event, EventKind
from armpa_opt.synchron.harness import Synchron, SynchronConfig
from armpa_opt.synchron.result import LegRecord, MissionResult, PlanRecord

__all__ = [
    "ArmpaConfig",
    "Event",
    "EventKind",
    "LegRecord",
    "MissionResult",
    "PlanRecord",
    "Synchron",
    "SynchronConfig",
    "build_mission",
    "read_config",
]
