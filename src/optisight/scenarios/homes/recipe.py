"""The recipe of a procedural home: what a scenario file holds, from which each seed draws a home.

A :class:`HomeRecipe` names the paper category it tests, the start room's type and the
constraints every instance must meet (how many doorways and which dead ends, how many objects,
where the robot starts). It is frozen, pydantic-validated data, so it round-trips through JSON:

>>> r = HomeRecipe(name="bed-a", category="semantic-disambiguation", room_type="bedroom",
...                required_dead_ends=("closet",))
>>> HomeRecipe.model_validate_json(r.model_dump_json()) == r
True
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

RoomType = Literal["bedroom", "office", "living_room", "kitchen"]
DeadEnd = Literal["closet", "bathroom", "balcony", "closed_door"]
"""Dead ends of the start room: an open closet (0.5-1.5 m deep), an ensuite bathroom, a glass
balcony door (a doorway closed by a glass pane) and a closed door of the exit's style."""
ObstacleLayout = Literal["none", "single", "staggered", "gap"]
"""Obstacles on the straight line to the way out: none, one, two in a row (staggered), or two
side by side leaving a gap of 0.8-1.0 m on the line."""
Viewpoint = Literal["normal", "wall_close", "grazing", "far", "tilted"]
"""How the robot starts: anywhere; facing a wall 0.3 m away; seeing the way out at a grazing
angle; 7 m or more from the way out; with the camera tilted down (``tilt_deg``)."""
StartView = Literal["any", "exit_hidden", "mirror", "glass"]
"""What the start view must (not) show: nothing special; the way out hidden; a mirror that
reflects a doorway; a glass pane (balcony door or partition)."""

Range = tuple[float, float]


class HomeRecipe(BaseModel):
    """The constraints of one home scenario; :func:`~optisight.scenarios.homes.generate_home`
    draws an instance per seed.

    Attributes:
        name: Short unique name (lowercase words joined by ``-``).
        category: The paper category (a :class:`~optisight.scenarios.scenario.Category` value).
        room_type: Type of the start room; it picks the furniture.
        doorways: ``(min, max)`` door-like openings in the start room (2-4), the way out included.
        required_dead_ends: Dead ends every instance has.
        optional_dead_ends: Pool the remaining dead ends are drawn from.
        min_open_dead_ends: Dead-end doorways that are open and passable (closet, bathroom).
        objects: ``(min, max)`` objects in the start room (4-15), clutter included.
        door_paintings: ``(min, max)`` door-like paintings on start-room walls.
        room_width_m: ``(min, max)`` centreline extent along X.
        room_depth_m: ``(min, max)`` centreline extent along Y.
        obstacles: Obstacles on the straight line to the way out.
        viewpoint: How the robot starts.
        start_view: What the start view must (not) show.
        glass_partition: Add a free-standing glass partition in the start room.
        tilt_deg: Camera tilt at the start (negative looks down); only with ``tilted``.
        description: What the recipe tests (one sentence).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = Field(pattern=r"^[a-z0-9]+(?:-[a-z0-9]+)*$")
    category: Literal[
        "single-obstacle",
        "two-obstacles",
        "semantic-disambiguation",
        "partial-observability",
        "extreme-viewpoint",
        "reflective-surface",
    ]
    room_type: RoomType
    doorways: tuple[int, int] = (2, 3)
    required_dead_ends: tuple[DeadEnd, ...] = ()
    optional_dead_ends: tuple[DeadEnd, ...] = ("closet", "closed_door")
    min_open_dead_ends: int = Field(default=0, ge=0, le=3)
    objects: tuple[int, int] = (5, 10)
    door_paintings: tuple[int, int] = (0, 1)
    room_width_m: Range = (4.0, 5.5)
    room_depth_m: Range = (3.6, 5.0)
    obstacles: ObstacleLayout = "none"
    viewpoint: Viewpoint = "normal"
    start_view: StartView = "any"
    glass_partition: bool = False
    tilt_deg: float = Field(default=0.0, ge=-60.0, le=30.0)
    description: str = ""

    @model_validator(mode="after")
    def _consistent(self) -> HomeRecipe:
        lo, hi = self.doorways
        if not 2 <= lo <= hi <= 4:
            raise ValueError(f"doorways must satisfy 2 <= min <= max <= 4, got {self.doorways}")
        if 1 + len(self.required_dead_ends) > hi:
            raise ValueError(
                f"{len(self.required_dead_ends)} required dead ends plus the way out exceed "
                f"doorways max {hi}: raise doorways or drop a required dead end"
            )
        if not self.optional_dead_ends and 1 + len(self.required_dead_ends) < lo:
            raise ValueError("doorways min cannot be met: add optional_dead_ends")
        o_lo, o_hi = self.objects
        if not 4 <= o_lo <= o_hi <= 15:
            raise ValueError(f"objects must satisfy 4 <= min <= max <= 15, got {self.objects}")
        if self.door_paintings[0] > self.door_paintings[1] or self.door_paintings[0] < 0:
            raise ValueError("door_paintings must be (min, max) with 0 <= min <= max")
        for label, (a, b) in (
            ("room_width_m", self.room_width_m),
            ("room_depth_m", self.room_depth_m),
        ):
            if not 2.5 <= a <= b <= 12.0:
                raise ValueError(f"{label} must satisfy 2.5 <= min <= max <= 12, got {(a, b)}")
        open_pool = {"closet", "bathroom"}
        n_open_req = sum(d in open_pool for d in self.required_dead_ends)
        if self.min_open_dead_ends > n_open_req and not (open_pool & set(self.optional_dead_ends)):
            raise ValueError("min_open_dead_ends needs closet or bathroom among the dead ends")
        if (self.tilt_deg != 0.0) != (self.viewpoint == "tilted"):
            raise ValueError("tilt_deg must be non-zero exactly when viewpoint is 'tilted'")
        return self
