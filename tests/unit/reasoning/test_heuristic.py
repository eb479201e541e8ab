"""The heuristic reasoner's decisions from grounder detections and FSM counters."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from optisight.errors import ConfigError
from optisight.perception.base import DOOR_PROMPTS
from optisight.reasoning.base import ReasonerContext, make_reasoner
from optisight.reasoning.heuristic import (
    HEURISTIC_DOOR_PROMPTS,
    HeuristicReasoner,
    HeuristicReasonerConfig,
    free_distance_ahead_m,
)
from optisight.reasoning.schema import NextAction
from optisight.types import Detection


def _det(label: str = "doorway", score: float = 0.8, box=(16.0, 12.0, 32.0, 48.0)) -> Detection:
    return Detection(label=label, score=score, box_xyxy=box, source="scripted")


def test_default_prompts_match_perception() -> None:
    assert HEURISTIC_DOOR_PROMPTS == DOOR_PROMPTS


def test_visible_door_gives_its_normalized_box(
    obs_factory: Callable, grounder_factory: Callable
) -> None:
    g = grounder_factory([_det("window", 0.99), _det("open door", 0.5), _det("doorway", 0.9)])
    r = HeuristicReasoner(g).ask("search", obs_factory(64, 48), ReasonerContext())
    assert g.calls == [DOOR_PROMPTS]
    assert r.target_visible and r.next_action is NextAction.APPROACH_TARGET
    assert r.target_box == (250.0, 250.0, 500.0, 1000.0)
    assert (r.used_vlm, r.backend, r.parse_mode, r.parse_ok, r.state) == (
        False,
        "heuristic",
        "direct",
        True,
        "search",
    )
    assert "doorway" in r.reasoning and r.raw_text == "" and r.error is None


@pytest.mark.parametrize(
    ("state", "counters", "expected"),
    [
        ("search", {}, NextAction.SCAN_AROUND),
        ("search", {"search_turned_deg": 270.0}, NextAction.SCAN_AROUND),
        ("search", {"search_turned_deg": 360.0}, NextAction.TURN_BACK),
        ("search", {"full_turns": 1}, NextAction.TURN_BACK),
        ("recover", {"full_turns": 2}, NextAction.TURN_BACK),
        ("navigate", {"full_turns": 2}, NextAction.SCAN_AROUND),
        ("search", {"full_turns": "garbage"}, NextAction.SCAN_AROUND),
    ],
)
def test_no_door_decisions(
    obs_factory: Callable,
    grounder_factory: Callable,
    state: str,
    counters: dict,
    expected: NextAction,
) -> None:
    g = grounder_factory([_det("doorway", 0.2)])  # below the default threshold
    r = HeuristicReasoner(g).ask(state, obs_factory(), ReasonerContext(counters=counters))
    assert not r.target_visible and r.target_box is None
    assert r.next_action is expected


def test_explore_forward_after_full_turn_uses_depth(
    obs_factory: Callable, grounder_factory: Callable
) -> None:
    cfg = HeuristicReasonerConfig(explore_forward_after_full_turn=True, min_free_ahead_m=1.0)
    reasoner = HeuristicReasoner(grounder_factory([]), cfg)
    ctx = ReasonerContext(counters={"full_turns": 1})
    assert reasoner.ask("search", obs_factory(depth_m=3.0), ctx).next_action is NextAction.GO_AHEAD
    assert reasoner.ask("search", obs_factory(depth_m=0.4), ctx).next_action is NextAction.TURN_BACK


def test_disallowed_decision_becomes_fallback(
    obs_factory: Callable, grounder_factory: Callable
) -> None:
    ctx = ReasonerContext(allowed_actions=(NextAction.SCAN_AROUND,))
    r = HeuristicReasoner(grounder_factory([_det()])).ask("find", obs_factory(), ctx)
    assert r.target_visible and r.next_action is NextAction.SCAN_AROUND


def test_threshold_and_custom_prompts(obs_factory: Callable, grounder_factory: Callable) -> None:
    g = grounder_factory([_det("exit sign", 0.4)])
    cfg = HeuristicReasonerConfig(score_threshold=0.3, prompts=("exit sign",))
    assert HeuristicReasoner(g, cfg).ask("search", obs_factory(), ReasonerContext()).target_visible
    assert g.calls == [("exit sign",)]
    strict = HeuristicReasoner(
        g, HeuristicReasonerConfig(score_threshold=0.5, prompts=("exit sign",))
    )
    assert not strict.ask("search", obs_factory(), ReasonerContext()).target_visible


def test_free_distance_ahead() -> None:
    from optisight.types import CameraIntrinsics, Observation, Pose

    depth = np.full((40, 50), np.inf, dtype=np.float32)
    depth[16:28, 20:30] = 0.8
    obs = Observation(
        rgb=np.zeros((40, 50, 3), np.uint8),
        depth_m=depth,
        intrinsics=CameraIntrinsics.from_hfov(79.0, 50, 40),
        T_world_camera=np.eye(4),
        pose=Pose(0, 0, 0),
        camera_tilt_rad=0.0,
        camera_height_m=1.0,
        time_s=0.0,
        step=0,
    )
    assert free_distance_ahead_m(obs) == pytest.approx(0.8)


def test_config_and_registry_errors(grounder_factory: Callable) -> None:
    with pytest.raises(ConfigError):
        HeuristicReasonerConfig(score_threshold=1.5)
    with pytest.raises(ConfigError):
        HeuristicReasonerConfig(prompts=())
    with pytest.raises(ConfigError, match="detect"):
        HeuristicReasoner(object())  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="choose one of: heuristic, openai"):
        make_reasoner("gpt")
    r = make_reasoner("heuristic", grounder=grounder_factory([]))
    assert isinstance(r, HeuristicReasoner) and r.uses_vlm is False


def test_flat_options_and_turned_deg_alias(
    obs_factory: Callable, grounder_factory: Callable
) -> None:
    r = make_reasoner("heuristic", grounder=grounder_factory([]), full_turn_deg=180.0)
    assert isinstance(r, HeuristicReasoner) and r.config.full_turn_deg == 180.0
    ctx = ReasonerContext(counters={"turned_deg": 190})
    assert r.ask("search", obs_factory(), ctx).next_action is NextAction.TURN_BACK
    with pytest.raises(ConfigError, match="unknown HeuristicReasonerConfig option"):
        HeuristicReasoner(grounder_factory([]), threshold=0.2)
