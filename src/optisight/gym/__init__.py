"""A Gymnasium environment around the OptiSight simulator: ``optisight/ExitRoom-v1``.

Needs the ``gym`` extra (``pip install 'optisight[gym]'``). The id is registered through the
``gymnasium.envs`` entry point when Gymnasium loads plugins, never by importing this package::

    import gymnasium
    env = gymnasium.make("optisight/ExitRoom-v1", suite="smoke", sensors="ideal")

See ``docs/gymnasium.md`` for the observation, action and reward definitions.
"""

from __future__ import annotations

from optisight.gym.spaces import decode_action, encode_action

__all__ = ["ENV_ID", "decode_action", "encode_action", "register_envs"]

ENV_ID = "optisight/ExitRoom-v1"
"""The Gymnasium id of :class:`optisight.gym.env.ExitRoomEnv`."""


def register_envs() -> None:
    """Register ``optisight/ExitRoom-v1`` (the ``gymnasium.envs`` entry point calls this)."""
    try:
        import gymnasium
    except ImportError as exc:
        from optisight.errors import MissingExtraError

        raise MissingExtraError("gym", "the Gymnasium environment") from exc
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="optisight.gym.env:ExitRoomEnv")
