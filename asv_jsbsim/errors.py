"""One exception hierarchy for everything a user can cause, and the exit codes of the CLI.

Every error a user can provoke (a bad scenario, flag, aircraft, output folder, an untrimmable
flight condition, an initial error outside the funnel, ...) is an :class:`AsvError`; the
command line turns it into one message and :data:`EXIT_USAGE`. Anything else escaping the
CLI is a bug of the tool (:data:`EXIT_INTERNAL`).
"""

from __future__ import annotations

__all__ = [
    "EXIT_DIVERGED",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_TERMINATED",
    "EXIT_USAGE",
    "AsvError",
    "ConfigurationError",
    "FunnelError",
    "JSBSimError",
    "OutputExistsError",
    "OutputLockedError",
    "PropertyNotFoundError",
    "ScenarioError",
    "StudyError",
    "Terminated",
    "ToleranceError",
    "TrimError",
    "UnknownPerturbationError",
    "UsageError",
    "VehicleDataError",
]

EXIT_OK = 0
#: A run left its flight envelope (results kept), a gate failed, or runs of a study errored.
EXIT_DIVERGED = 1
#: Bad input: scenario, flag, file, environment.
EXIT_USAGE = 2
#: An unexpected failure of the tool itself (a bug; reported without a traceback unless -v).
EXIT_INTERNAL = 3
EXIT_INTERRUPTED = 130
#: SIGTERM (128 + 15), after the same clean-up as Ctrl-C.
EXIT_TERMINATED = 143


class Terminated(KeyboardInterrupt):
    """SIGTERM (``kill``, ``timeout``, a CI job limit), raised by the CLI's handler: unwinds as
    Ctrl-C does, so temporary files and folders, recordings and child processes are cleaned
    up; the command exits with :data:`EXIT_TERMINATED`."""


class AsvError(Exception):
    """Base of every error a user can cause; ``str(err)`` is the message shown."""


class UsageError(AsvError):
    """A bad command-line flag or combination of flags."""


class TelemetryError(AsvError, RuntimeError):
    """The Rerun viewer or server asked for cannot be reached or started (e.g. a port taken)."""


class ConfigurationError(AsvError, ValueError):
    """Parameters that cannot work together (controller gains, sample period vs dt, ...)."""


class UnknownPerturbationError(AsvError, KeyError):
    """A perturbation name no plant knows."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class ScenarioError(AsvError):
    """A scenario that cannot be used; ``problems`` lists every issue as 'path: message'."""

    def __init__(self, source: str, problems: list[str]) -> None:
        self.source, self.problems = source, problems
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{source}: {len(problems)} problem(s):\n{lines}")


class VehicleDataError(AsvError, ValueError):
    """Aircraft or reset file missing, malformed, or lacking an element/property."""


class JSBSimError(AsvError, RuntimeError):
    """JSBSim could not load or initialise the aircraft."""


class PropertyNotFoundError(JSBSimError, KeyError):
    """A JSBSim property name the aircraft does not have (e.g. a misspelt ablation switch)."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class TrimError(AsvError, RuntimeError):
    """JSBSim's trim failed or ended outside the usable envelope."""


class FunnelError(ConfigurationError):
    """The initial tracking error lies outside the prescribed funnel ρ0 (eq. 14)."""


class OutputExistsError(AsvError):
    """The output folder already holds results and overwriting was not asked for."""


class OutputLockedError(AsvError):
    """Another running command holds the output folder."""


class StudyError(AsvError):
    """A study that cannot start or resume (bad dispersion, results of another study, ...)."""


class ToleranceError(AsvError):
    """A tolerances or baseline file that cannot be used; ``problems`` lists every issue."""

    def __init__(self, source: str, problems: list[str]) -> None:
        self.source, self.problems = source, problems
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{source}: {len(problems)} problem(s):\n{lines}")
