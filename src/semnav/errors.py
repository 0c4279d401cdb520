"""Typed failures raised by semnav. Every user-facing error derives from :class:`SemNavError`."""

from __future__ import annotations


class SemNavError(Exception):
    """Base class of every error semnav raises on purpose.

    Attributes:
        exit_code: the command line's exit status for it (2: a user-facing error; see :mod:`semnav.cli`).
    """

    exit_code: int = 2


class DependencyNotInstalled(SemNavError, ImportError):
    """An optional part was used without its extra installed.

    The message always says which ``pip install`` fixes it.
    """

    def __init__(self, what: str, extra: str, package: str | None = None) -> None:
        pkg = f" ({package})" if package else ""
        super().__init__(f"{what} needs an optional dependency{pkg}: pip install \"semnav[{extra}]\"")
        self.extra = extra


class ConfigError(SemNavError, ValueError):
    """A configuration value or key is invalid (unknown key, wrong type, out of range)."""


class UnknownCategory(SemNavError, ValueError):
    """A target name that no category of the worlds matches (:func:`semnav.categories.resolve`).

    The message is one line: the name, the closest names the vocabulary knows, and how to pass any name
    through (``--no-strict``). ``suggestions`` holds the close category names.
    """

    def __init__(self, message: str, name: str, suggestions: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.name = name
        self.suggestions = suggestions


class LimitExceeded(SemNavError):
    """An input or a requested size is beyond a limit of :class:`~semnav.limits.LimitsConfig`.

    The message is one line naming the input, the limit and the ``--set limits.<key>=N`` that raises it.

    Attributes:
        key: the dotted setting of the limit (``"limits.line_mb"``).
        limit: its value.
    """

    def __init__(self, message: str, key: str = "", limit: int = 0) -> None:
        super().__init__(message)
        self.key = key
        self.limit = limit

    def __reduce__(self) -> tuple[type, tuple[str, str, int]]:  # pickles back from a worker with its fields
        return type(self), (str(self), self.key, self.limit)


class HouseValidationError(SemNavError, ValueError):
    """A house layout is malformed. The message names the house and the offending field."""

    def __init__(self, house_id: str, field: str, problem: str) -> None:
        super().__init__(f"house {house_id!r}: {field}: {problem}")
        self.house_id = house_id
        self.field = field
        self.problem = problem


class ProcTHORFormatError(SemNavError, ValueError):
    """A ProcTHOR house or asset file cannot be read. The message names the file, line and field."""


class SemMapFormatError(SemNavError, ValueError):
    """A SemExp / PONI semantic-map or episode file cannot be read, or refuses to load a pickled global.

    The message is one line naming the file (and the scene, floor or field at fault).
    """


class RendererUnavailable(SemNavError, RuntimeError):
    """No headless OpenGL (EGL) context could be created."""


class EpisodeSamplingError(SemNavError, RuntimeError):
    """No valid episode could be sampled (e.g. no reachable target in a house)."""


class NoPathFound(SemNavError, RuntimeError):
    """No path exists between two points on a map."""


class NoFrontiers(SemNavError, ValueError):
    """A planner was asked to choose among zero frontiers."""


class VLMError(SemNavError, RuntimeError):
    """A vision-language model request failed (only raised outside the agent loop)."""


class VLMFatalError(VLMError):
    """The frontier scorer cannot give meaningful scores, so the run must stop.

    Raised out of ``scorer.score`` (through the agent and the episode) instead of a fallback score:
    an evaluation must treat it as fatal, not as one episode's error record. The message is one
    line naming the endpoint without credentials. ``exit_code`` is the CLI's exit status for it.
    """

    exit_code: int = 3


class VLMEndpointError(VLMFatalError):
    """The endpoint refused the scorer outright; not retried, because no retry can succeed.

    Authentication (HTTP 401 / 403), an unknown model or wrong path (HTTP 404), or a connection
    that cannot be opened (refused, unresolvable host).
    """


class VLMFailureRateExceeded(VLMFatalError):
    """More scorer calls than allowed returned the fallback score (failed or unparsable answers).

    The threshold is the scorer's ``max_failure_rate`` over its last ``failure_window`` calls.
    """
