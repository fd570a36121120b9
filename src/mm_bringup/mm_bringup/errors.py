"""Errors of the scenario runner and recorder."""
from mm_common.errors import MMError


class BringupError(MMError):
    """Base of mm_bringup's errors."""


class ScenarioError(BringupError, ValueError):
    """A scenario, variant, setting or ``--set`` is invalid; the message lists the valid names."""


class RunFailed(BringupError, RuntimeError):
    """A run could not complete (a node died, no /clock, a timeout); the message says why."""
