"""Exception types raised at the toolkit's boundary.

Every error a user can cause derives from :class:`ArmpaError`; the CLI turns
it into one readable line and a non-zero exit code.
"""


class ArmpaError(ValueError):
    """Base class of every error caused by bad input or an unusable setup."""


class ConfigError(ArmpaError):
    """A configuration value (TOML, CLI option, constructor field) is invalid."""

    def __init__(self, field: str, message: str):
        self.field = field
        super().__init__(f"{field}: {message}")


class InputError(ArmpaError):
    """An input file or problem instance is malformed or cannot be solved as posed."""


class SolverUnavailableError(ArmpaError):
    """A solver's optional backend is not installed."""
