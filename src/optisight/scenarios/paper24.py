"""The ``paper24`` suite: 24 "Get out of the room" scenarios, 4 per challenge category.

The categories follow the paper's experiments: (i) a single obstacle between start and exit,
(ii) two obstacles, (iii) semantic disambiguation (closet doors, windows, door-like paintings),
(iv) partial observability (the exit must be searched for), (v) extreme viewpoints and
(vi) reflective surfaces (mirrors, glass).

Every layout leaves about 1.5 m around and between obstacles (the agent keeps 0.5 m from
furniture), starts at least 0.3 m from walls (except the deliberate 0.4 m facing-a-wall case)
and ends in an exit corridor at least 1.4 m wide and 1.5 m deep. Start-room coordinates are
on wall centrelines; ``rect_polygon(w, d)`` spans ``[0, w] x [0, d]``.

The scenarios are Python literals of the plan data (:class:`RoomPlan` ...), so that they stay
readable, reviewed and type-checked next to the generator; ``optisight scenarios export --suite
paper24 --out DIR`` writes each as a scenario file that runs identically.
"""

from __future__ import annotations

import math

from optisight.scenarios.generators import (
    ExitPlan,
    Furniture,
    RoomPlan,
    WallFeature,
    l_polygon,
    rect_polygon,
)
from optisight.scenarios.scenario import Category, Scenario, plan_scenario
from optisight.types import Pose

C = Category


def _pose(x_m: float, y_m: float, yaw_deg: float) -> Pose:
    return Pose(x_m, y_m, math.radians(yaw_deg))


def make_scenario(
    category: Category,
    index: int,
    title: str,
    plan: RoomPlan,
    start: Pose,
    description: str,
    **kwargs: object,
) -> Scenario:
    """A versioned ``exit-<category>-<NN>-v1`` scenario built from a plan (data, no closure)."""
    return plan_scenario(
        f"exit-{category.value}-{index:02d}-v1",
        category,
        title,
        plan,
        start,
        description=description,
        **kwargs,
    )


def _single_obstacle() -> list[Scenario]:
    cat = C.SINGLE_OBSTACLE
    return [
        make_scenario(
            cat,
            1,
            "A box between the start and the exit, 5 x 4 m room",
            RoomPlan(
                "so01",
                rect_polygon(5.0, 4.0),
                ExitPlan(at=(2.5, 4.0)),
                furniture=(Furniture("box", (2.5, 2.1), size=(0.6, 0.6, 0.6)),),
            ),
            _pose(2.5, 0.8, 90.0),
            "The exit is straight ahead and visible; a 0.6 m box stands on the direct line "
            "1 m in front of the robot. Tests obstacle detection in Scan and a bypass plan.",
        ),
        make_scenario(
            cat,
            2,
            "A rotated table before an east exit with an open leaf, 6 x 5 m",
            RoomPlan(
                "so02",
                rect_polygon(6.0, 5.0),
                ExitPlan(at=(6.0, 3.6), width_m=1.0, leaf="open_right"),
                furniture=(Furniture("table", (3.4, 2.6), yaw_deg=30.0),),
                wall_material="paint_white",
                floor_material="tile_floor",
            ),
            _pose(1.0, 1.4, 24.0),
            "A table turned 30 deg sits on the diagonal to an exit whose door leaf is open into "
            "the corridor. Tests bypassing an oriented obstacle and passing a door with a leaf.",
        ),
        make_scenario(
            cat,
            3,
            "A potted plant on the diagonal in a small 4 x 4 m room",
            RoomPlan(
                "so03",
                rect_polygon(4.0, 4.0),
                ExitPlan(at=(1.2, 4.0), width_m=0.85),
                furniture=(Furniture("plant", (2.0, 2.0)),),
                wall_material="paint_green",
                floor_material="carpet",
            ),
            _pose(2.6, 0.8, 113.6),
            "A round plant stands on the diagonal line to an off-centre exit in a small room. "
            "Tests a round obstacle and a narrow 0.85 m doorway near a corner.",
        ),
        make_scenario(
            cat,
            4,
            "A sofa in front of the exit of an L-shaped 8 x 6 m room",
            RoomPlan(
                "so04",
                l_polygon(8.0, 6.0, 3.0, 2.5),
                ExitPlan(at=(2.5, 6.0), width_m=1.0),
                furniture=(Furniture("sofa", (2.5, 3.3)),),
                wall_material="paint_blue",
            ),
            _pose(2.5, 1.0, 90.0),
            "An L-shaped room; the exit is straight ahead in the far wall of the long leg with a "
            "1.9 m sofa across the direct line. Tests a wide bypass around a long obstacle.",
        ),
    ]


def _two_obstacles() -> list[Scenario]:
    cat = C.TWO_OBSTACLES
    return [
        make_scenario(
            cat,
            1,
            "A staggered pair of boxes forcing an S-bypass, 6 x 6.5 m",
            RoomPlan(
                "to01",
                rect_polygon(6.0, 6.5),
                ExitPlan(at=(3.0, 6.5), width_m=1.0),
                furniture=(
                    Furniture("box", (2.5, 2.0), size=(1.4, 0.5, 0.7)),
                    Furniture("box", (3.5, 4.0), size=(1.4, 0.5, 0.7)),
                ),
            ),
            _pose(3.0, 0.8, 90.0),
            "Two long boxes overlap the direct line from alternate sides, 1.5 m apart. Tests "
            "planning an S-shaped bypass and re-scanning after the first obstacle.",
        ),
        make_scenario(
            cat,
            2,
            "A chair then a table on the diagonal to the exit, 7 x 6.5 m",
            RoomPlan(
                "to02",
                rect_polygon(7.0, 6.5),
                ExitPlan(at=(4.5, 6.5)),
                furniture=(
                    Furniture("chair", (2.6, 2.3)),
                    Furniture("table", (4.0, 4.3)),
                ),
                wall_material="paint_white",
                floor_material="wood_floor",
            ),
            _pose(2.0, 0.8, 66.0),
            "A chair and, further on, a table both cut the diagonal line to the exit. Tests "
            "two obstacles of different kinds met one after the other.",
        ),
        make_scenario(
            cat,
            3,
            "Two obstacles in a long corridor-shaped start room, 3.4 x 8 m",
            RoomPlan(
                "to03",
                rect_polygon(3.4, 8.0),
                ExitPlan(at=(1.7, 8.0)),
                furniture=(
                    Furniture("box", (1.1, 3.0), size=(1.0, 0.6, 0.6)),
                    Furniture("table", (2.3, 5.4), size=(1.0, 0.6, 0.75)),
                ),
                wall_material="paint_green",
                floor_material="tile_floor",
            ),
            _pose(1.7, 0.8, 90.0),
            "A narrow, long start room: a box from the left and a small table from the right "
            "each cut the centre line. Tests slaloming with little lateral room and a 7 m run.",
        ),
        make_scenario(
            cat,
            4,
            "A sofa and a potted plant in a large 8 x 6 m room",
            RoomPlan(
                "to04",
                rect_polygon(8.0, 6.0),
                ExitPlan(at=(0.0, 4.5), width_m=1.1, height_m=2.2, leaf="open_left"),
                furniture=(
                    Furniture("sofa", (4.8, 2.7), yaw_deg=-25.0),
                    Furniture("plant", (2.2, 3.6)),
                ),
                wall_material="paint_beige",
                floor_material="carpet",
            ),
            _pose(7.0, 1.2, 155.0),
            "A large room crossed diagonally: a rotated sofa, then a plant near the west exit. "
            "Tests a long multi-waypoint bypass across a big room.",
        ),
    ]


def _semantic() -> list[Scenario]:
    cat = C.SEMANTIC_DISAMBIGUATION
    return [
        make_scenario(
            cat,
            1,
            "The exit doorway beside a closed closet door, 5 x 4 m",
            RoomPlan(
                "sd01",
                rect_polygon(5.0, 4.0),
                ExitPlan(at=(3.4, 4.0), corridor_length_m=2.4),
                features=(WallFeature("closet_door", (1.6, 4.0), 0.8, 2.1),),
            ),
            _pose(2.5, 0.9, 90.0),
            "Two door-like openings on the wall ahead: a closed closet door on the left and the "
            "open exit doorway on the right. Tests choosing the passable one.",
        ),
        make_scenario(
            cat,
            2,
            "The exit between a window and a painting on the east wall, 6 x 4.5 m",
            RoomPlan(
                "sd02",
                rect_polygon(6.0, 4.5),
                ExitPlan(at=(6.0, 2.2), corridor_length_m=2.2),
                features=(
                    WallFeature("window", (6.0, 3.85), 0.8, 1.2, bottom_m=0.9),
                    WallFeature(
                        "painting",
                        (6.0, 0.8),
                        0.8,
                        0.6,
                        bottom_m=1.2,
                        material="painting_landscape",
                    ),
                ),
                wall_material="paint_white",
                floor_material="wood_floor",
            ),
            _pose(1.0, 2.2, 0.0),
            "The wall ahead holds a window, the exit and a landscape painting. Tests rejecting "
            "rectangular openings that are not doors.",
        ),
        make_scenario(
            cat,
            3,
            "A door-like painting straight ahead, the real exit to the side, 5 x 5 m",
            RoomPlan(
                "sd03",
                rect_polygon(5.0, 5.0),
                ExitPlan(at=(5.0, 3.8)),
                features=(WallFeature("door_painting", (2.5, 5.0), 0.9, 1.9, bottom_m=0.02),),
                furniture=(Furniture("bed", (0.9, 2.2), yaw_deg=90.0),),
                wall_material="paint_blue",
                floor_material="carpet",
            ),
            _pose(2.5, 1.0, 90.0),
            "The first thing in view is a life-size painting of a door; the exit is on the "
            "right wall, a bed on the left. Tests that a painted door is not taken for an exit.",
        ),
        make_scenario(
            cat,
            4,
            "Closet door, window and a door painting around the exit, 7 x 5 m",
            RoomPlan(
                "sd04",
                rect_polygon(7.0, 5.0),
                ExitPlan(at=(4.6, 5.0), corridor_length_m=2.4),
                features=(
                    WallFeature("closet_door", (2.0, 5.0), 0.8, 2.1),
                    WallFeature("window", (7.0, 2.5), 1.2, 1.2, bottom_m=0.9),
                    WallFeature("door_painting", (0.0, 2.6), 0.9, 1.9, bottom_m=0.02),
                ),
                wall_material="paint_beige",
                floor_material="tile_floor",
            ),
            _pose(3.5, 1.0, 90.0),
            "Four door-like candidates on three walls: a closet door, a window, a painted door "
            "and the exit. Tests disambiguation with several distractors in view.",
        ),
    ]


def _partial() -> list[Scenario]:
    cat = C.PARTIAL_OBSERVABILITY
    return [
        make_scenario(
            cat,
            1,
            "The exit directly behind the start heading, 5 x 4 m",
            RoomPlan("po01", rect_polygon(5.0, 4.0), ExitPlan(at=(2.5, 0.0))),
            _pose(2.5, 1.3, 90.0),
            "The robot faces the wall opposite the exit, so the first view shows no door. "
            "Tests active search by rotation.",
        ),
        make_scenario(
            cat,
            2,
            "The exit around the corner of an L-shaped 7 x 6 m room",
            RoomPlan(
                "po02",
                l_polygon(7.0, 6.0, 3.5, 3.0),
                ExitPlan(at=(1.2, 6.0)),
                wall_material="paint_white",
                floor_material="wood_floor",
            ),
            _pose(5.8, 1.5, 0.0),
            "The exit is in the far leg of an L and hidden from the start by the inner corner "
            "at every heading. Tests search that moves, not only rotates.",
        ),
        make_scenario(
            cat,
            3,
            "The exit on a side wall outside the field of view, 6 x 4 m",
            RoomPlan(
                "po03",
                rect_polygon(6.0, 4.0),
                ExitPlan(at=(0.0, 2.0)),
                furniture=(
                    Furniture("shelf", (3.0, 3.6)),
                    Furniture("chair", (5.2, 1.0)),
                ),
                wall_material="paint_green",
                floor_material="carpet",
            ),
            _pose(3.0, 2.0, 90.0),
            "The exit is 90 deg to the left of the start heading, beyond the 79 deg field of "
            "view; a shelf is ahead. Tests a directed search turn.",
        ),
        make_scenario(
            cat,
            4,
            "The exit hidden behind a tall wardrobe, 7 x 6.5 m",
            RoomPlan(
                "po04",
                rect_polygon(7.0, 6.5),
                ExitPlan(at=(5.5, 6.5)),
                furniture=(Furniture("wardrobe", (3.9, 4.3), yaw_deg=-36.0),),
                wall_material="paint_beige",
                floor_material="wood_floor",
            ),
            _pose(1.5, 1.0, 54.0),
            "A 2 m wardrobe stands between the start and the exit and hides the doorway from the "
            "start. Tests search around tall furniture, then a bypass.",
        ),
    ]


def _extreme() -> list[Scenario]:
    cat = C.EXTREME_VIEWPOINT
    return [
        make_scenario(
            cat,
            1,
            "Start facing a wall at 0.4 m, 5 x 4 m",
            RoomPlan("ev01", rect_polygon(5.0, 4.0), ExitPlan(at=(0.0, 1.2))),
            _pose(2.5, 3.54, 90.0),
            "The robot centre is 0.4 m from the wall it faces; the first image is a blank wall "
            "filling the view. Tests near-range depth and turning away safely.",
            start_jitter_m=0.1,
        ),
        make_scenario(
            cat,
            2,
            "The exit seen at a grazing angle along its wall, 7 x 4 m",
            RoomPlan(
                "ev02",
                rect_polygon(7.0, 4.0),
                ExitPlan(at=(5.6, 4.0)),
                wall_material="paint_white",
                floor_material="tile_floor",
            ),
            _pose(0.8, 3.0, 5.0),
            "The robot looks along the exit wall: the doorway is 5 m away and seen nearly "
            "edge-on. Tests door localisation under strong perspective.",
        ),
        make_scenario(
            cat,
            3,
            "A narrow exit 7.4 m away at the end of an 8 x 4 m room",
            RoomPlan(
                "ev03",
                rect_polygon(8.0, 4.0),
                ExitPlan(at=(8.0, 2.0), width_m=0.8, height_m=2.0),
                furniture=(Furniture("plant", (4.0, 0.6)),),
                wall_material="paint_blue",
                floor_material="wood_floor",
            ),
            _pose(0.6, 2.0, 0.0),
            "A 0.8 m doorway at 7.4 m covers only a few pixels. Tests detection of small, far "
            "targets and a long straight approach.",
        ),
        make_scenario(
            cat,
            4,
            "Camera tilted 40 deg down at the start, 5 x 4 m",
            RoomPlan(
                "ev04",
                rect_polygon(5.0, 4.0),
                ExitPlan(at=(3.0, 4.0)),
                furniture=(Furniture("chair", (4.2, 1.0)),),
                wall_material="paint_green",
                floor_material="tile_floor",
            ),
            _pose(2.0, 1.0, 80.0),
            "The episode starts with the camera looking 40 deg down at the floor, so the door "
            "is above the image. Tests recovering a level view before searching.",
            start_tilt_deg=-40.0,
        ),
    ]


def _reflective() -> list[Scenario]:
    cat = C.REFLECTIVE_SURFACE
    return [
        make_scenario(
            cat,
            1,
            "A mirror opposite the exit shows the doorway, 5 x 4 m",
            RoomPlan(
                "rs01",
                rect_polygon(5.0, 4.0),
                ExitPlan(at=(2.5, 0.0)),
                features=(WallFeature("mirror", (2.5, 4.0), 1.4, 1.6, bottom_m=0.4),),
            ),
            _pose(2.5, 2.4, 90.0),
            "The robot faces a mirror that reflects the exit behind it. Tests that a reflected "
            "doorway is not taken for the exit.",
        ),
        make_scenario(
            cat,
            2,
            "A side-wall mirror reflecting the exit, with a box, 6 x 5 m",
            RoomPlan(
                "rs02",
                rect_polygon(6.0, 5.0),
                ExitPlan(at=(4.2, 5.0)),
                features=(WallFeature("mirror", (6.0, 3.5), 1.4, 1.6, bottom_m=0.4),),
                furniture=(Furniture("box", (3.0, 2.8), size=(0.6, 0.6, 0.6)),),
                wall_material="paint_white",
                floor_material="wood_floor",
            ),
            _pose(1.5, 1.2, 27.0),
            "A mirror on the right wall shows a second, virtual doorway beside the real one; a "
            "box blocks the direct line. Tests mirror rejection plus obstacle avoidance.",
        ),
        make_scenario(
            cat,
            3,
            "A glass partition between the start and the exit, 6 x 5 m",
            RoomPlan(
                "rs03",
                rect_polygon(6.0, 5.0),
                ExitPlan(at=(1.5, 5.0)),
                glass=(((0.0, 2.6), (3.6, 2.6)),),
                furniture=(Furniture("cylinder", (5.5, 0.5)),),
                wall_material="paint_blue",
                floor_material="tile_floor",
            ),
            _pose(1.5, 0.9, 90.0),
            "The exit is visible through a glass wall that spans most of the room. Tests that "
            "see-through glass is treated as solid and bypassed at its open end.",
        ),
        make_scenario(
            cat,
            4,
            "A free-standing glass pane and a mirror opposite the exit, 7 x 5 m",
            RoomPlan(
                "rs04",
                rect_polygon(7.0, 5.0),
                ExitPlan(at=(7.0, 3.8), width_m=1.0),
                features=(WallFeature("mirror", (0.0, 3.6), 1.4, 1.6, bottom_m=0.4),),
                glass=(((4.2, 1.8), (4.2, 3.3)),),
                wall_material="paint_beige",
                floor_material="carpet",
            ),
            _pose(2.0, 2.5, 0.0),
            "A glass pane stands across the direct line to the east exit, and a mirror on the "
            "west wall shows the exit when the robot turns. Tests both reflective surfaces.",
        ),
    ]


def paper24() -> list[Scenario]:
    """The 24 scenarios, in category order."""
    return [
        *_single_obstacle(),
        *_two_obstacles(),
        *_semantic(),
        *_partial(),
        *_extreme(),
        *_reflective(),
    ]
