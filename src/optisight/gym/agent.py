"""Drive an :class:`~optisight.gym.env.ExitRoomEnv` with the OptiSight agent (or a baseline).

The adapter does what :func:`optisight.evaluation.runner.run_episode` does around the policy:
it asks the policy until a decision carries an action, writes the ``decision`` and
``transition`` events (and the policy's own events) into the environment's trace, and hands the
policy the last step result. So the metrics at the end of an episode equal those of
``optisight run`` for the same scenario, seed and configuration.
"""

from __future__ import annotations

from typing import Any

from optisight.agent.base import Decision, Policy
from optisight.errors import ConfigError
from optisight.evaluation.config import RunConfig
from optisight.evaluation.runner import MAX_IDLE_DECISIONS, PolicyStuckError
from optisight.gym.env import ExitRoomEnv
from optisight.gym.spaces import encode_action
from optisight.types import Action, StepResult


class GymPolicyAdapter:
    """An OptiSight policy acting in an ExitRoom environment through the Gymnasium API.

    Args:
        env: The environment (wrapped or not); its ``unwrapped`` must be an ``ExitRoomEnv``.
        config: The run configuration naming the agent, grounder and reasoner (default: the
            same defaults as ``optisight run``).

    Call :meth:`reset` after each ``env.reset`` and :meth:`act` with the step results.
    """

    def __init__(self, env: Any, config: RunConfig | None = None) -> None:
        base = getattr(env, "unwrapped", env)
        if not isinstance(base, ExitRoomEnv):
            raise ConfigError(f"GymPolicyAdapter needs an ExitRoomEnv, got {type(base).__name__}")
        self.env = base
        self.config = (config or RunConfig()).resolved()
        if self.config.sim_config.render_segmentation and not base.sim_config.render_segmentation:
            raise ConfigError(
                f"grounder {self.config.grounder!r} reads the ground-truth segmentation; make the "
                "env with sim_config=dataclasses.replace(EVAL_SIM_CONFIG, render_segmentation=True)"
            )
        self.policy: Policy | None = None
        self.last_decision: Decision | None = None
        self._last: StepResult | None = None
        self._steps = 0

    def reset(self) -> None:
        """Build a fresh policy for the episode the environment has just reset."""
        from optisight.evaluation.policies import build_policy

        self.close()
        env = self.env
        assert env.oracle is not None
        self.policy, _ = build_policy(self.config, env.scenario, env.episode_seed, env.oracle)
        self.policy.reset(env.observation, env.scenario.instruction, env.emit)
        self._last, self._steps = None, 0

    def act(self, step: tuple[Any, ...] | None = None) -> dict[str, Any]:
        """The next action (a sample of the env's action space).

        Args:
            step: What ``env.step`` returned for the previous action (``None`` right after a
                reset); the policy gets the simulator's full step result from the env.
        """
        if self.policy is None:
            raise ConfigError("call adapter.reset() after env.reset()")
        if step is not None:
            self._last = self.env.last_result
        for _ in range(MAX_IDLE_DECISIONS + 1):
            decision = self.policy.act(self.env.observation, self._last)
            self._trace_decision(decision)
            if decision.action is not None:
                return encode_action(decision.action)
            if decision.done:
                return encode_action(Action.stop())
            self._last = None  # the policy has seen that step's result
        raise PolicyStuckError(f"{MAX_IDLE_DECISIONS + 1} decisions in a row without an action")

    def close(self) -> None:
        """Release the policy's resources."""
        if self.policy is not None:
            self.policy.close()
            self.policy = None

    def _trace_decision(self, decision: Decision) -> None:
        self.last_decision = decision
        step = self.env.observation.step
        self.env.emit({"type": "decision", "step": step, **decision.to_dict()})
        if decision.next_state != decision.state:
            self.env.emit(
                {
                    "type": "transition",
                    "step": step,
                    "from": decision.state.value,
                    "to": decision.next_state.value,
                    "reason": decision.reason,
                }
            )
