"""Simulator backends by short registry name, imported lazily.

>>> sorted(SIMULATORS)
['habitat', 'mujoco']
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from optisight.errors import ConfigError, MissingExtraError
from optisight.sim.base import SimConfig, Simulator

if TYPE_CHECKING:
    from optisight.scenarios.scenario import Scenario

SIMULATORS: dict[str, str] = {
    "mujoco": "optisight.sim.mujoco.simulator:MujocoSimulator",
    "habitat": "optisight.sim.habitat:HabitatSimulator",
}
"""Registry: name -> ``module:Class``; each class takes ``(scenario, config)``."""

_EXTRAS = {"habitat": ("habitat", "habitat_sim")}
"""Backends that need an optional dependency: name -> (extra, top-level module)."""


def make_simulator(name: str, scenario: Scenario, config: SimConfig | None = None) -> Simulator:
    """Build the simulator backend ``name`` for ``scenario``.

    Args:
        name: A key of :data:`SIMULATORS` (``mujoco`` or ``habitat``).
        scenario: The scenario to simulate.
        config: Robot, camera and action settings (defaults if ``None``).

    Raises:
        ConfigError: ``name`` is unknown; the message lists the valid names.
        MissingExtraError: The backend's optional dependency is not installed.
    """
    try:
        target = SIMULATORS[name]
    except KeyError:
        raise ConfigError(
            f"unknown simulator {name!r}; choose one of: {', '.join(sorted(SIMULATORS))}"
        ) from None
    module_name, cls_name = target.split(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        extra = _EXTRAS.get(name)
        if extra is not None and (exc.name or "").split(".")[0] == extra[1]:
            raise MissingExtraError(extra[0], f"the {name!r} simulator") from exc
        raise
    cls = getattr(module, cls_name)
    return cls(scenario, config if config is not None else SimConfig())  # type: ignore[no-any-return]
