"""Set-of-marks candidates from real renders: kinds, depth facts, dead ends, numbering."""

from __future__ import annotations

import pytest

from optisight.perception.candidates import depth_facts, mark_kind, marks_from_detections
from optisight.perception.depth_geometry import DepthGeometryGrounder
from optisight.perception.sim_semantic import SimSemanticGrounder
from optisight.types import Observation


@pytest.fixture(scope="module")
def closet_view() -> Observation:
    """The smoke scene with the exit (a corridor) beside a closed closet door, rendered."""
    from optisight.scenarios.suites import get_scenario
    from optisight.sim.base import SimConfig
    from optisight.sim.mujoco.simulator import MujocoSimulator

    with MujocoSimulator(get_scenario("smoke-closet-door-v1"), SimConfig(320, 240)) as sim:
        obs, _ = sim.reset(seed=0)
    return obs


def test_marks_carry_kinds_and_depth_facts_that_tell_the_corridor_from_the_closet(
    closet_view: Observation,
) -> None:
    dets = SimSemanticGrounder().detect(closet_view, ["doorway", "closet door", "chair"])
    marks = marks_from_detections(closet_view, dets)
    kinds = {m.kind: m for m in marks}
    assert set(kinds) == {"doorway", "closet_door"}
    assert [m.id for m in marks] == list(range(1, len(marks) + 1))
    assert [m.box_xyxy[0] for m in marks] == sorted(m.box_xyxy[0] for m in marks)
    door, closet = kinds["doorway"], kinds["closet_door"]
    assert door.facts["depth_beyond_m"] > 1.0 and door.facts["floor_beyond_seen"]
    assert closet.facts["depth_beyond_m"] < 0.3
    assert 0.6 < door.facts["width_m"] < 1.2 and 1.0 < door.facts["distance_m"] < 4.0
    assert not door.facts["dead_end_seen"]


def test_a_known_dead_end_is_flagged(closet_view: Observation) -> None:
    dets = SimSemanticGrounder().detect(closet_view, ["doorway"])
    first = marks_from_detections(closet_view, dets)[0]
    gt_door = next(o for o in closet_view.ground_truth.openings if o.is_exit)
    centre = gt_door.corners_world[:2].mean(axis=0)[:2]
    flagged = marks_from_detections(closet_view, dets, dead_ends_xy=[tuple(centre)])[0]
    assert not first.facts["dead_end_seen"] and flagged.facts["dead_end_seen"]


def test_depth_geometry_candidates_include_its_doorways_and_detect_is_unchanged(
    closet_view: Observation,
) -> None:
    g = DepthGeometryGrounder()
    plain = g.detect(closet_view, ["doorway"])
    cands = g.detect_candidates(closet_view)
    assert [d.box_xyxy for d in plain] == [
        d.box_xyxy for d in cands if "rejected" not in d.attributes
    ]
    assert g.detect(closet_view, ["doorway"])[0].box_xyxy == plain[0].box_xyxy
    assert all(
        d.attributes["kind"] in ("window", "closet_door")
        for d in cands
        if "rejected" in d.attributes
    )
    marks = marks_from_detections(closet_view, cands)
    assert marks and marks[0].kind == "doorway" and marks[0].source == "depth-geometry"


def test_kinds_and_facts_on_edge_cases(closet_view: Observation) -> None:
    assert mark_kind("mirror") == "mirror" and mark_kind("window") == "window"
    assert mark_kind("glass door") == "opening"
    facts = depth_facts(closet_view, (0, 0, 3, 3))
    assert set(facts) >= {"distance_m", "depth_beyond_m", "width_m", "bearing_left_deg"}
    assert facts["bearing_left_deg"] > 0  # the top-left corner lies left of the axis


def test_the_chosen_mark_leads_back_to_its_detection(closet_view: Observation) -> None:
    from optisight.perception.candidates import propose_marks

    dets = SimSemanticGrounder().detect(closet_view, ["doorway", "closet door"])
    proposed = propose_marks(closet_view, dets)
    assert [m.id for m in proposed.marks] == sorted(proposed.detections)
    for m in proposed.marks:
        det = proposed.detection(m.id)
        assert det is not None and det.box_xyxy == m.box_xyxy
    assert proposed.detection(None) is None and proposed.detection(99) is None
