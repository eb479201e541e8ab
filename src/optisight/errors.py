"""The OptiSight exception tree.

Every error the library raises on purpose derives from :class:`OptiSightError`, and its
message says what to change::

    OptiSightError
    ├── ConfigError             a bad option, unknown backend name, malformed file
    │   ├── SceneSpecError      a scene or scenario file that does not validate
    │   └── MissingExtraError   an optional dependency is not installed (names the pip command)
    ├── SimulatorError          the simulator could not be built, reset or stepped
    │   └── RendererError       no usable OpenGL/EGL context (headless set-up advice inside)
    ├── PerceptionError         a grounder failed on an input
    ├── ReasonerError           the reasoner could not produce a reply
    ├── RemoteError             a call to another process failed
    │   ├── RemoteUnavailable   connection refused / DNS / the server is down
    │   ├── RemoteTimeout       no answer within the timeout
    │   ├── RemoteProtocolError the answer was not what the wire schema says
    │   └── RemoteAuthError     401/403: wrong or missing token
    ├── PlanningError           no plan could be made (the agent treats it as a recoverable event)
    └── EvaluationError         an evaluation run cannot proceed (e.g. config mismatch on resume)
"""

from __future__ import annotations


class OptiSightError(Exception):
    """Base class of every error raised by OptiSight on purpose."""


class ConfigError(OptiSightError, ValueError):
    """A configuration value, backend name or input file is invalid."""


class SceneSpecError(ConfigError):
    """A scene or scenario description does not validate; the message names the field."""


class MissingExtraError(ConfigError, ImportError):
    """An optional dependency is missing.

    Args:
        extra: The package extra that provides it (``server``, ``ray``, ``habitat`` ...).
        feature: What needed it, in words.
    """

    def __init__(self, extra: str, feature: str) -> None:
        self.extra = extra
        install = f"pip install 'optisight[{extra}]'"
        if extra in TORCH_EXTRAS:
            install = f"{TORCH_INSTALL} && {install}"
        super().__init__(
            f"{feature} needs the optional dependencies of the '{extra}' extra; "
            f"install them with: {install}"
        )


TORCH_INSTALL = "pip install torch==2.14.1 torchvision==0.29.1"
"""torch and torchvision pinned together (the Makefile's ``TORCH_PINS``): installed first, so
an extra that needs torch does not pull another multi-GB build."""

TORCH_EXTRAS = frozenset({"server"})
"""Extras whose packages need torch."""


class SimulatorError(OptiSightError, RuntimeError):
    """The simulator could not be built, reset or stepped."""


class RendererError(SimulatorError):
    """No usable rendering context."""


class PerceptionError(OptiSightError, RuntimeError):
    """A grounder failed on its input."""


class ReasonerError(OptiSightError, RuntimeError):
    """The reasoner could not produce a reply."""


class RemoteError(OptiSightError, RuntimeError):
    """A call to another process failed."""


class RemoteUnavailable(RemoteError):  # noqa: N818 - reads as a condition
    """The remote server cannot be reached."""


class RemoteTimeout(RemoteError):  # noqa: N818
    """The remote server did not answer in time."""


class RemoteProtocolError(RemoteError):
    """The remote answer does not follow the wire schema (bad JSON, wrong version, 4xx/5xx)."""


class RemoteAuthError(RemoteError):
    """The remote server refused the credentials."""


class PlanningError(OptiSightError, RuntimeError):
    """No plan could be produced."""


class EvaluationError(OptiSightError, RuntimeError):
    """An evaluation run cannot proceed."""
