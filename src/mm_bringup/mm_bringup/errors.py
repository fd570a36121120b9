"""Errors of the scenario runner and recorder."""
from mm_common.errors import MMError


class BringupError(MMError):
    """Base of mm_bringup's errors."""


class ScenarioError(BringupError, ValueError):
    """A scenario, variant, setting or ``--set`` is invalid; the message lists the valid names."""


class EvaluationError(BringupError, ValueError):
    """A recording cannot be evaluated (a topic the evaluation needs is missing or too short); the
    message names the topic and how many messages it has."""


class InvalidProcStat(BringupError, ValueError):
    """A ``/proc/<pid>/stat`` text is not a stat line (no ``(comm)`` or too few fields after it);
    the message quotes its start."""


class RunFailed(BringupError, RuntimeError):
    """A run could not complete (a node died, no /clock, a timeout); the message says why."""
