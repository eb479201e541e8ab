"""Policy registry: ``--agent NAME`` -> a :class:`~optisight.agent.base.Policy` for one episode.

The registry is explicit data (:data:`POLICIES`: name -> :class:`PolicySpec`); a policy's
module is imported only when it is built, and nothing registers itself on import. Every policy
receives a :class:`PolicyContext` (its config, the robot's action sizes, the injected roles),
which carries no ground truth. Only a policy whose spec declares ``privileged=True``
(``oracle-path``) also receives :class:`PrivilegedInputs` (the scene oracle); the factories of
the others take the context alone, so they cannot be handed the oracle.

Adding a policy: write ``build(context) -> Policy`` (or ``build(context, privileged)`` for a
privileged one) in a module of this package and add its :class:`PolicySpec` here.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from optisight.agent.base import Policy
from optisight.agent.config import AgentConfig
from optisight.errors import ConfigError
from optisight.perception.base import Grounder
from optisight.reasoning.base import Reasoner


@dataclass(frozen=True)
class MotionSpec:
    """The robot's default action sizes (from the simulator's configuration).

    Attributes:
        forward_step_m: Default length of a move, metres.
        turn_step_deg: Default angle of a turn, degrees.
    """

    forward_step_m: float = 0.25
    turn_step_deg: float = 10.0


class Components(Protocol):
    """The injected roles of a run, built on first use (a policy that needs no reasoner
    builds none)."""

    def grounder(self) -> Grounder:
        """The configured grounder (the same object on every call)."""
        ...

    def reasoner(self) -> Reasoner:
        """The configured reasoner (the same object on every call)."""
        ...


@dataclass(frozen=True)
class PolicyContext:
    """What every policy may receive. It holds no oracle and no ground truth.

    Attributes:
        agent_config: The agent's constants (the FSM's; the baselines read a few).
        motion: The robot's default action sizes.
        components: The grounder and reasoner, built on first use.
    """

    agent_config: AgentConfig
    motion: MotionSpec
    components: Components


class PathOracle(Protocol):
    """What a privileged policy reads of the scene oracle (world metres)."""

    def shortest_path(self, xy: Any) -> np.ndarray:
        """``(N, 2)`` waypoints from ``xy`` into the success region (empty: no path)."""
        ...

    def is_free(self, xy: Any) -> bool:
        """Whether the robot fits at ``xy``."""
        ...

    def is_success(self, xy: Any) -> bool:
        """Whether ``xy`` lies in the success region."""
        ...


@dataclass(frozen=True)
class PrivilegedInputs:
    """Ground truth, handed only to policies that declare ``privileged=True``.

    Attributes:
        oracle: The scene oracle of the episode (the one the metrics use).
        widened: Builds the same scene's oracle for a robot radius larger by the given metres,
            or ``None`` when the oracle cannot be rebuilt (an external navmesh).
    """

    oracle: Any
    widened: Callable[[float], PathOracle] | None = None


PolicyFactory = Callable[[PolicyContext], Policy]
"""Builds an unprivileged policy."""

PrivilegedPolicyFactory = Callable[[PolicyContext, PrivilegedInputs], Policy]
"""Builds a privileged policy."""


@dataclass(frozen=True)
class PolicySpec:
    """One registry entry.

    Attributes:
        target: ``"module:function"`` of the factory, imported when the policy is built.
        privileged: True if the policy reads ground truth (it then gets the oracle and its
            results are an upper bound, not a method).
        summary: One line for listings.
    """

    target: str
    privileged: bool = False
    summary: str = ""


POLICIES: dict[str, PolicySpec] = {
    "optisight": PolicySpec(
        "optisight.agent.fsm:build_optisight", summary="the state-driven FSM (the method)"
    ),
    "oracle-path": PolicySpec(
        "optisight.agent.baselines.oracle_path:build_oracle_path",
        privileged=True,
        summary="PRIVILEGED upper bound: follows the oracle's shortest path",
    ),
    "random-doorway": PolicySpec(
        "optisight.agent.baselines.random_doorway:build_random_doorway",
        summary="spins, then drives through a uniformly chosen visible doorway",
    ),
    "spin-and-go": PolicySpec(
        "optisight.agent.baselines.spin_and_go:build_spin_and_go",
        summary="naive upstream baseline: turn until a door is detected, drive at it",
    ),
    "vlm-every-step": PolicySpec(
        "optisight.agent.baselines.vlm_every_step:build_vlm_every_step",
        summary="asks the reasoner at every control step and executes its answer",
    ),
}
"""Every policy by registry name."""


def policy_names() -> list[str]:
    """All registered policy names, sorted."""
    return sorted(POLICIES)


def policy_spec(name: str) -> PolicySpec:
    """The spec of policy ``name``; an unknown name lists the valid ones."""
    try:
        return POLICIES[name]
    except KeyError:
        raise ConfigError(
            f"unknown agent {name!r}; choose one of: {', '.join(policy_names())}"
        ) from None


def make_policy(
    name: str, context: PolicyContext, privileged: PrivilegedInputs | None = None
) -> Policy:
    """Build policy ``name``.

    Args:
        name: A key of :data:`POLICIES`.
        context: What every policy receives.
        privileged: Ground truth; passed on only if the policy's spec is privileged (required
            then), never to the others.

    Raises:
        ConfigError: Unknown name, or a privileged policy without ``privileged``.
    """
    spec = policy_spec(name)
    module, func = spec.target.split(":")
    factory = getattr(importlib.import_module(module), func)
    if not spec.privileged:
        return factory(context)  # type: ignore[no-any-return]
    if privileged is None:
        raise ConfigError(
            f"agent {name!r} is privileged and needs the scene oracle; build it through the "
            "evaluation runner or pass PrivilegedInputs"
        )
    return factory(context, privileged)  # type: ignore[no-any-return]
