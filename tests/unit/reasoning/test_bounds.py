"""The oracle and random reasoners (the bounds) and the heuristic's set-of-marks answers."""

from __future__ import annotations

import math

import pytest

from optisight.errors import ConfigError
from optisight.reasoning.base import ReasonerContext, make_reasoner, reasoner_is_oracle
from optisight.reasoning.oracle import ORACLE_LABEL, exit_opening, opening_view
from optisight.reasoning.schema import NextAction
from optisight.types import Mark, Observation, Pose

from .conftest import ScriptedGrounder, make_observation

A = NextAction


@pytest.fixture(scope="module")
def smoke_views() -> dict[str, Observation]:
    """Real MuJoCo renders of two smoke scenes: exit ahead, exit to the right, exit to the left."""
    from optisight.scenarios.suites import get_scenario
    from optisight.sim.base import SimConfig
    from optisight.sim.mujoco.simulator import MujocoSimulator

    out = {}
    cfg = SimConfig(width=160, height=120)
    with MujocoSimulator(get_scenario("smoke-single-obstacle-v1"), cfg) as sim:
        out["ahead"], _ = sim.reset(seed=0)
    with MujocoSimulator(get_scenario("smoke-turn-around-v1"), cfg) as sim:
        for name, yaw_deg in (("right", 30.0), ("left", 150.0)):
            opts = {"start_pose": Pose(1.5, 1.6, math.radians(yaw_deg))}
            out[name], _ = sim.reset(seed=0, options=opts)
    return out


def test_oracle_sees_the_exit_ahead_and_picks_the_mark_that_covers_it(smoke_views) -> None:
    obs = smoke_views["ahead"]
    view = opening_view(obs, exit_opening(obs))
    assert view.box_xyxy is not None and abs(view.bearing_left_deg) < 10
    x0, y0, x1, y1 = view.box_xyxy
    decoy = Mark(1, "opening", (0.0, 0.0, 20.0, 20.0))
    exit_mark = Mark(2, "opening", (x0 - 2, y0 - 2, x1 + 2, y1 + 2))
    oracle = make_reasoner("oracle")
    reply = oracle.ask("search", obs, ReasonerContext(marks=(decoy, exit_mark)))
    assert reply.target_visible and reply.mark == 2
    assert reply.next_action is A.APPROACH_TARGET
    assert reply.reasoning.startswith(ORACLE_LABEL) and reply.backend == "oracle"
    assert not reply.used_vlm and oracle.is_oracle and reasoner_is_oracle("oracle")
    alone = oracle.ask("search", obs, ReasonerContext(marks=(decoy,)))
    assert alone.target_visible and alone.mark is None and alone.target_phrase == "exit doorway"


@pytest.mark.parametrize(("view", "action"), [("right", A.TURN_RIGHT), ("left", A.TURN_LEFT)])
def test_oracle_turns_toward_an_exit_out_of_view(smoke_views, view: str, action) -> None:
    reply = make_reasoner("oracle").ask("recover", smoke_views[view], ReasonerContext())
    assert not reply.target_visible and reply.target_box is None and reply.mark is None
    assert reply.next_action is action


def test_oracle_needs_ground_truth() -> None:
    with pytest.raises(ConfigError, match="ground truth"):
        make_reasoner("oracle").ask("search", make_observation(), ReasonerContext())
    with pytest.raises(ConfigError, match="valid options"):
        make_reasoner("oracle", grid_size=3)


def test_random_reasoner_is_seeded_per_scenario_and_seed_and_always_valid() -> None:
    marks = (Mark(1, "opening", (0, 0, 10, 10)), Mark(3, "opening", (20, 0, 30, 10)))
    ctx = ReasonerContext(marks=marks, allowed_actions=(A.TURN_LEFT, A.TURN_RIGHT))
    obs = make_observation()

    def answers(scenario: str, seed: int) -> list[tuple[bool, int | None, A]]:
        r = make_reasoner("random", scenario_id=scenario, seed=seed)
        return [
            (x.target_visible, x.mark, x.next_action)
            for x in (r.ask("search", obs, ctx) for _ in range(40))
        ]

    a = answers("s1", 0)
    assert a == answers("s1", 0)
    assert a != answers("s1", 1) and a != answers("s2", 0)
    assert {m for v, m, _ in a if v} == {1, 3} and all(m is None for v, m, _ in a if not v)
    assert {act for *_, act in a} == {A.TURN_LEFT, A.TURN_RIGHT}
    assert not reasoner_is_oracle("random")
    with pytest.raises(ConfigError, match="scenario_id, seed"):
        make_reasoner("random", temperature=1.0)


def test_heuristic_answers_marks_from_geometry_without_calling_the_grounder() -> None:
    grounder = ScriptedGrounder()
    heuristic = make_reasoner("heuristic", grounder=grounder)
    marks = (
        Mark(1, "mirror", (0, 0, 10, 30), {"width_m": 0.9, "depth_beyond_m": 4.0}),
        Mark(2, "doorway", (12, 0, 22, 30), {"width_m": 0.9, "depth_beyond_m": 1.4}),
        Mark(
            3,
            "doorway",
            (24, 0, 34, 30),
            {"width_m": 0.9, "depth_beyond_m": 3.0, "dead_end_seen": True},
        ),
        Mark(4, "opening", (36, 0, 46, 30), {"width_m": 2.5, "depth_beyond_m": 5.0}),
        Mark(5, "opening", (48, 0, 58, 30), {"width_m": 0.8, "depth_beyond_m": 0.3}),
    )
    reply = heuristic.ask("search", make_observation(), ReasonerContext(marks=marks))
    assert reply.mark == 2 and reply.target_visible
    assert reply.next_action is A.APPROACH_TARGET
    assert "no VLM" in reply.reasoning and grounder.calls == [] and reply.grounder_calls == 0
    none = heuristic.ask("search", make_observation(), ReasonerContext(marks=marks[2:3]))
    assert none.mark is None and not none.target_visible
    assert none.next_action is A.SCAN_AROUND
    plain = heuristic.ask("search", make_observation(), ReasonerContext())
    assert plain.grounder_calls == 1 and len(grounder.calls) == 1
