"""The one error root of the project and its subsystem branches.

Every error names the offending object in its message. Failed plans are not
errors: they are values (see ``planners.result.PlanStatus``).
"""

from __future__ import annotations


class JoineryError(Exception):
    """Root of every error raised on purpose by Joinery."""


class InputError(JoineryError):
    """Bad task input: names the file, the element and what is wrong.

    ``problems`` holds every problem found in the file (the message lists them all).
    """

    def __init__(self, path: str, problems: list[str]):
        self.path = path
        self.problems = list(problems)
        lines = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"{path}: {len(self.problems)} problem(s):\n{lines}")


class GeometryError(InputError):
    """The assembly's geometry does not close or cannot be derived."""


class ProgramError(JoineryError):
    """An ASP program failed to parse or ground (names the .lp file and part)."""


class PlanValidationError(JoineryError):
    """A plan failed independent replay through the transition system."""


class SkillError(JoineryError):
    """A skill plugin problem: unknown action, duplicate skill, plugin that fails to load,
    or a skill that raised while it ran."""


class DomainError(JoineryError):
    """A task-domain plugin problem: unknown domain, two domains with one name, a broken plugin."""


class SimulationError(JoineryError):
    """The simulated world cannot be built or driven."""


class ConfigError(InputError):
    """A task file with an unknown key, a wrong type or a missing file."""


class PerceptionError(JoineryError):
    """Perception or grasping cannot go on: unknown class or task, empty masks, views that
    miss the object, degenerate rays, an unusable hand description or exemplar."""


class ClusterError(JoineryError):
    """Work handed to Ray failed: a call raised, or its worker died on every try (names the call)."""


class RecordError(JoineryError):
    """Files of a command's record could not be written (a full disk, say): names each file and why.

    What could be written stays in place; ``problems`` lists the files that are missing."""

    def __init__(self, where: str, problems: list[str]):
        self.where = where
        self.problems = list(problems)
        super().__init__(f"{where}: " + "; ".join(self.problems))
