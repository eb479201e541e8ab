"""The backend names the CLI offers, read from the registries (one function per registry).

``--agent``, ``--grounder``, ``--fallback-grounder``, ``--reasoner`` and ``--sim`` take their
``choices`` from here, and a config file or ``--set`` naming an unknown backend is refused with
the same lists, so a backend added to its registry is offered everywhere at once.
"""

from __future__ import annotations

from optisight.errors import ConfigError


def policy_names() -> tuple[str, ...]:
    """Registered policies (``optisight`` and the baselines)."""
    from optisight.agent.registry import policy_names as registered

    return tuple(registered())


def grounder_names() -> tuple[str, ...]:
    """Registered grounder backends."""
    from optisight.perception.base import GROUNDERS

    return tuple(sorted(GROUNDERS))


def reasoner_names() -> tuple[str, ...]:
    """Registered reasoner backends."""
    from optisight.reasoning.base import REASONERS

    return tuple(sorted(REASONERS))


def simulator_names() -> tuple[str, ...]:
    """Registered simulator backends."""
    from optisight.sim.registry import SIMULATORS

    return tuple(sorted(SIMULATORS))


def backend_choices() -> dict[str, tuple[str, ...]]:
    """RunConfig field -> the names it may take."""
    grounders = grounder_names()
    return {
        "agent": policy_names(),
        "grounder": grounders,
        "fallback_grounder": grounders,
        "reasoner": reasoner_names(),
        "sim": simulator_names(),
    }


def check_backend_names(values: dict[str, str | None], option: str) -> None:
    """Raise a ConfigError naming the valid choices for any unknown backend in ``values``.

    Args:
        values: RunConfig field -> name (``None`` means not used, e.g. no fallback grounder).
        option: Where the values came from, for the message.
    """
    choices = backend_choices()
    for key, name in values.items():
        if name is not None and name not in choices[key]:
            raise ConfigError(
                f"{option}: unknown {key} {name!r}; choose one of: {', '.join(choices[key])}"
            )
