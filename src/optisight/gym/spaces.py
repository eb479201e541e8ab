"""Observation and action spaces of the ExitRoom environment, and action conversion.

The action is a ``Dict`` of a discrete ``kind`` (the index into :data:`ACTION_KINDS`) and one
float64 parameter per unit; each kind reads only its own parameter:

=================  ==================  ========================================
kind               parameter           meaning
=================  ==================  ========================================
``move_forward``   ``distance_m``      metres, ``[0, MAX_MOVE_M]``
``move_backward``  ``distance_m``      metres, ``[0, MAX_MOVE_M]``
``turn_left``      ``angle_deg``       degrees counter-clockwise, ``[0, 180]``
``turn_right``     ``angle_deg``       degrees clockwise, ``[0, 180]``
``set_tilt``       ``tilt_deg``        absolute camera tilt, ``TILT_LIMITS_DEG``
``wait``           ``wait_s``          seconds, ``[0, MAX_WAIT_S]``
``stop``           (none)              ends the episode
=================  ==================  ========================================

>>> from optisight.types import Action
>>> decode_action(encode_action(Action.turn(-37.5)))
Action(kind=<ActionKind.TURN_RIGHT: 'turn_right'>, amount=37.5)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from optisight.errors import ConfigError
from optisight.types import Action, ActionKind, Observation

ACTION_KINDS: tuple[ActionKind, ...] = tuple(ActionKind)
"""Discrete action index -> kind (the order of :class:`~optisight.types.ActionKind`)."""

MAX_MOVE_M = 1.0
"""Longest move one action may ask for, in metres."""

MAX_TURN_DEG = 180.0
"""Largest turn one action may ask for, in degrees."""

MAX_WAIT_S = 5.0
"""Longest wait one action may ask for, in seconds."""

TILT_LIMITS_DEG = (-80.0, 30.0)
"""Camera tilt range in degrees (the MuJoCo simulator clamps to the same range)."""

_PARAM_OF: dict[ActionKind, str | None] = {
    ActionKind.MOVE_FORWARD: "distance_m",
    ActionKind.MOVE_BACKWARD: "distance_m",
    ActionKind.TURN_LEFT: "angle_deg",
    ActionKind.TURN_RIGHT: "angle_deg",
    ActionKind.SET_TILT: "tilt_deg",
    ActionKind.WAIT: "wait_s",
    ActionKind.STOP: None,
}
_BOUNDS: dict[str, tuple[float, float]] = {
    "distance_m": (0.0, MAX_MOVE_M),
    "angle_deg": (0.0, MAX_TURN_DEG),
    "tilt_deg": TILT_LIMITS_DEG,
    "wait_s": (0.0, MAX_WAIT_S),
}


def action_space() -> Any:
    """The ``Dict`` action space (see the module docstring)."""
    from gymnasium import spaces

    params = {
        name: spaces.Box(low=lo, high=hi, shape=(), dtype=np.float64)
        for name, (lo, hi) in _BOUNDS.items()
    }
    return spaces.Dict({"kind": spaces.Discrete(len(ACTION_KINDS)), **params})


def observation_space(width: int, height: int, depth_far_m: float) -> Any:
    """The ``Dict`` observation space for images of ``width`` x ``height`` pixels.

    Keys: ``rgb`` (H, W, 3) uint8; ``depth_m`` (H, W) float32 metres (``inf`` where nothing
    was hit within ``depth_far_m``); ``pose`` (3,) float64 ``(x_m, y_m, yaw_rad)`` as the
    robot's odometry estimates it; ``camera_tilt_rad`` (1,) float64 (negative looks down).
    """
    from gymnasium import spaces

    del depth_far_m  # the far limit reads as inf, so the space is unbounded above
    lo, hi = (np.deg2rad(t) for t in TILT_LIMITS_DEG)
    return spaces.Dict(
        {
            "rgb": spaces.Box(0, 255, shape=(height, width, 3), dtype=np.uint8),
            "depth_m": spaces.Box(0.0, np.inf, shape=(height, width), dtype=np.float32),
            "pose": spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float64),
            "camera_tilt_rad": spaces.Box(lo, hi, shape=(1,), dtype=np.float64),
        }
    )


def to_gym_observation(obs: Observation) -> dict[str, np.ndarray]:
    """An OptiSight observation as a sample of :func:`observation_space`."""
    p = obs.pose
    return {
        "rgb": obs.rgb,
        "depth_m": obs.depth_m,
        "pose": np.array([p.x_m, p.y_m, p.yaw_rad], dtype=np.float64),
        "camera_tilt_rad": np.array([obs.camera_tilt_rad], dtype=np.float64),
    }


def encode_action(action: Action) -> dict[str, Any]:
    """An :class:`~optisight.types.Action` as a sample of :func:`action_space` (exact)."""
    out: dict[str, Any] = {"kind": ACTION_KINDS.index(action.kind)}
    for name, (lo, _) in _BOUNDS.items():
        out[name] = np.float64(max(lo, 0.0))
    param = _PARAM_OF[action.kind]
    if param is not None:
        lo, hi = _BOUNDS[param]
        if not lo <= action.amount <= hi:
            raise ConfigError(
                f"{action} is outside the environment's range for {param}: [{lo:g}, {hi:g}]"
            )
        out[param] = np.float64(action.amount)
    return out


def decode_action(sample: Any) -> Action:
    """A sample of :func:`action_space` as an :class:`~optisight.types.Action`.

    Raises:
        ConfigError: The sample is not a mapping with a valid ``kind`` index, or its parameter
            is out of range.
    """
    if not hasattr(sample, "__getitem__") or "kind" not in sample:
        raise ConfigError(
            f"an ExitRoom action is a dict with 'kind' (0..{len(ACTION_KINDS) - 1}) and "
            f"{', '.join(_BOUNDS)}; got {sample!r}"
        )
    index = int(np.asarray(sample["kind"]).item())
    if not 0 <= index < len(ACTION_KINDS):
        raise ConfigError(f"action kind must be in 0..{len(ACTION_KINDS) - 1}, got {index}")
    kind = ACTION_KINDS[index]
    param = _PARAM_OF[kind]
    if param is None:
        return Action(kind, 0.0)
    if param not in sample:
        raise ConfigError(f"action {kind.value} needs its parameter {param!r}")
    amount = float(np.asarray(sample[param]).item())
    lo, hi = _BOUNDS[param]
    if not lo <= amount <= hi:
        raise ConfigError(f"{param} of {kind.value} must be in [{lo:g}, {hi:g}], got {amount:g}")
    return Action(kind, amount)
