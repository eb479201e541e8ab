"""Frozen value types shared by every layer.

Conventions, stated once:

* **World frame**: right-handed, Z up (MuJoCo's), metres. The floor is the plane ``z = 0``.
  A planar pose is ``(x_m, y_m, yaw_rad)``; ``yaw_rad = 0`` faces +X and positive yaw turns
  counter-clockwise (to the left) seen from above.
* **Camera frame** (``p_camera``): OpenCV convention — +X right, +Y down, +Z forward along the
  optical axis. Depth images hold the Z coordinate of this frame ("z-depth", not ray length).
* ``T_world_camera`` is a 4x4 homogeneous transform mapping camera-frame points to world points:
  ``p_world = T_world_camera @ [p_camera, 1]``.
* **Camera tilt**: ``tilt_rad`` is the pitch of the head camera about its own X axis; negative
  tilts look down (the Scan state uses ``-40 deg``). Pan is fixed to the body.
* **Images**: RGB is ``(H, W, 3) uint8``; depth is ``(H, W) float32`` metres, ``inf`` where
  nothing was hit within the far clip; pixel ``(u, v)`` = (column, row), pixel centres at
  integer coordinates.
* **Boxes**: ``box_xyxy`` in pixels, ``(x_min, y_min, x_max, y_max)``, exclusive of nothing —
  plain floats.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.floating[Any]]
"""Any floating-point numpy array."""


@dataclass(frozen=True)
class Pose:
    """A planar robot pose on the floor, in the world frame.

    Attributes:
        x_m: X position in metres.
        y_m: Y position in metres.
        yaw_rad: Heading in radians, counter-clockwise from +X.
    """

    x_m: float
    y_m: float
    yaw_rad: float

    @property
    def xy(self) -> np.ndarray:
        """The position as a ``(2,)`` float array."""
        return np.array([self.x_m, self.y_m], dtype=float)

    @property
    def yaw_deg(self) -> float:
        """The heading in degrees."""
        return math.degrees(self.yaw_rad)

    def to_dict(self) -> dict[str, float]:
        """A JSON-ready dict."""
        return {"x_m": self.x_m, "y_m": self.y_m, "yaw_rad": self.yaw_rad}

    @classmethod
    def from_dict(cls, d: dict[str, float]) -> Pose:
        """Inverse of :meth:`to_dict`."""
        return cls(float(d["x_m"]), float(d["y_m"]), float(d["yaw_rad"]))


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics with square pixels.

    Attributes:
        width: Image width in pixels.
        height: Image height in pixels.
        fx: Focal length along X in pixels.
        fy: Focal length along Y in pixels.
        cx: Principal point X in pixels.
        cy: Principal point Y in pixels.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_hfov(cls, hfov_deg: float, width: int, height: int) -> CameraIntrinsics:
        """Intrinsics of an ideal camera with the given horizontal field of view.

        >>> k = CameraIntrinsics.from_hfov(90.0, 640, 480)
        >>> round(k.fx, 6), k.cx, k.cy
        (320.0, 319.5, 239.5)
        """
        if not 0.0 < hfov_deg < 180.0:
            raise ValueError(f"hfov_deg must be in (0, 180), got {hfov_deg}")
        if width <= 0 or height <= 0:
            raise ValueError(f"image size must be positive, got {width}x{height}")
        f = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        return cls(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def hfov_deg(self) -> float:
        """Horizontal field of view in degrees."""
        return math.degrees(2.0 * math.atan((self.width / 2.0) / self.fx))

    @property
    def vfov_deg(self) -> float:
        """Vertical field of view in degrees."""
        return math.degrees(2.0 * math.atan((self.height / 2.0) / self.fy))

    @property
    def K(self) -> np.ndarray:  # noqa: N802 - the conventional name
        """The 3x3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, width: int, height: int) -> CameraIntrinsics:
        """The same camera at another resolution."""
        sx, sy = width / self.width, height / self.height
        return CameraIntrinsics(
            width,
            height,
            self.fx * sx,
            self.fy * sy,
            (self.cx + 0.5) * sx - 0.5,
            (self.cy + 0.5) * sy - 0.5,
        )

    def to_dict(self) -> dict[str, float]:
        """A JSON-ready dict."""
        return {
            "width": self.width,
            "height": self.height,
            "fx": self.fx,
            "fy": self.fy,
            "cx": self.cx,
            "cy": self.cy,
        }


class SemanticClass(str, enum.Enum):
    """Coarse semantic classes every instance in a scene belongs to."""

    FLOOR = "floor"
    WALL = "wall"
    CEILING = "ceiling"
    DOORWAY = "doorway"  # an opening in a wall (its frame/jambs), passable
    DOOR_LEAF = "door_leaf"  # an open door panel beside a doorway
    CLOSET_DOOR = "closet_door"  # a closed door: looks like a door, not passable
    WINDOW = "window"
    PAINTING = "painting"
    MIRROR = "mirror"
    GLASS = "glass"
    FURNITURE = "furniture"
    OBSTACLE = "obstacle"
    LIGHT = "light"
    ROBOT = "robot"
    OTHER = "other"


@dataclass(frozen=True)
class InstanceInfo:
    """One entry of the simulator's instance label table.

    Attributes:
        instance_id: The id used in the instance segmentation image.
        name: A unique, human-readable name (e.g. ``"table_1"``).
        label: The open-vocabulary label (e.g. ``"table"``, ``"doorway"``).
        semantic_class: The coarse class.
        is_exit: True for the doorway that leads out of the start room.
    """

    instance_id: int
    name: str
    label: str
    semantic_class: SemanticClass
    is_exit: bool = False


@dataclass(frozen=True)
class OpeningTruth:
    """A flat, door-like region of the scene in 3D (ground truth).

    Doorways are holes, so segmentation alone cannot show them; the oracle projects these
    quads into the image (and tests them against depth for occlusion) to get masks.

    Attributes:
        instance_id: The instance id its frame/panel geoms carry in the segmentation.
        name: The name in the scene spec.
        kind: ``doorway``, ``window``, ``closet_door``, ``door_painting`` or ``mirror``.
        corners_world: ``(4, 3)`` corners of the clear opening (or panel face), in order
            bottom-left, bottom-right, top-right, top-left seen from the start-room side.
        is_exit: True for the exit doorway.
    """

    instance_id: int
    name: str
    kind: str
    corners_world: np.ndarray
    is_exit: bool = False


@dataclass(frozen=True)
class GroundTruth:
    """Privileged simulator ground truth attached to an observation.

    Only the oracle grounder (``sim-semantic``) and the metrics may read this. Agent logic,
    mapping and planning never do.

    Attributes:
        instance_ids: ``(H, W) int32`` instance id per pixel, ``-1`` for background.
        instances: The label table, keyed by instance id.
        openings: Door-like regions in 3D (doorways, windows, closet doors, door paintings,
            mirrors).
        true_pose: The robot's true pose (``Observation.pose`` is the odometry estimate), or
            ``None`` if the simulator did not say.
        T_world_camera_true: ``(4, 4)`` true camera-to-world transform, or ``None``.
    """

    instance_ids: np.ndarray
    instances: dict[int, InstanceInfo]
    openings: tuple[OpeningTruth, ...] = ()
    true_pose: Pose | None = None
    T_world_camera_true: np.ndarray | None = field(default=None, repr=False)


@dataclass(frozen=True)
class Observation:
    """What the robot's head camera and odometry deliver at one step.

    Attributes:
        rgb: ``(H, W, 3) uint8`` colour image.
        depth_m: ``(H, W) float32`` z-depth in metres; ``inf`` where nothing was hit, ``0`` (or
            ``nan``) where a modelled sensor gave no valid reading (unknown, not free).
        intrinsics: The camera intrinsics.
        T_world_camera: ``(4, 4)`` camera-to-world transform (OpenCV camera axes) of the
            odometry pose ``pose``.
        pose: The robot's planar pose as its odometry estimates it (exact with the ``ideal``
            sensor profile; dead-reckoned from noisy motion with ``realistic``).
        camera_tilt_rad: The current camera pitch (negative looks down).
        camera_height_m: Height of the optical centre above the floor at zero tilt.
        time_s: Simulated time since reset in seconds.
        step: Number of actions executed since reset.
        ground_truth: Simulator ground truth, for the oracle and metrics only.
    """

    rgb: np.ndarray
    depth_m: np.ndarray
    intrinsics: CameraIntrinsics
    T_world_camera: np.ndarray
    pose: Pose
    camera_tilt_rad: float
    camera_height_m: float
    time_s: float
    step: int
    ground_truth: GroundTruth | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        h, w = self.intrinsics.height, self.intrinsics.width
        if self.rgb.shape != (h, w, 3) or self.rgb.dtype != np.uint8:
            raise ValueError(
                f"rgb must be ({h}, {w}, 3) uint8, got {self.rgb.shape} {self.rgb.dtype}"
            )
        if self.depth_m.shape != (h, w) or self.depth_m.dtype != np.float32:
            raise ValueError(
                f"depth_m must be ({h}, {w}) float32, got {self.depth_m.shape} {self.depth_m.dtype}"
            )
        if self.T_world_camera.shape != (4, 4):
            raise ValueError(f"T_world_camera must be 4x4, got {self.T_world_camera.shape}")


@dataclass(frozen=True)
class Detection:
    """One grounded object in an image.

    Attributes:
        label: The prompt (or canonical label) this detection answers, e.g. ``"doorway"``.
        score: Confidence in ``[0, 1]``.
        box_xyxy: ``(x_min, y_min, x_max, y_max)`` in pixels.
        mask: ``(H, W) bool`` pixel mask, or ``None`` if the backend gives boxes only.
        source: The backend that produced it (``"sim-semantic"``, ``"depth-geometry"``, ...).
        attributes: Backend-specific extras (JSON-ready), e.g. a fitted plane.
    """

    label: str
    score: float
    box_xyxy: tuple[float, float, float, float]
    mask: np.ndarray | None = field(default=None, repr=False)
    source: str = ""
    attributes: dict[str, Any] = field(default_factory=dict)

    @property
    def box_center(self) -> tuple[float, float]:
        """The box centre ``(u, v)`` in pixels."""
        x0, y0, x1, y1 = self.box_xyxy
        return ((x0 + x1) / 2.0, (y0 + y1) / 2.0)


MARK_KINDS: tuple[str, ...] = (
    "doorway",
    "closet_door",
    "door_painting",
    "mirror",
    "window",
    "glass",
    "opening",
)
"""What perception thinks a marked candidate is (``opening``: a door-like region, unclassified)."""


@dataclass(frozen=True)
class Mark:
    """A numbered candidate drawn on the image the reasoner sees (set-of-marks prompting).

    Attributes:
        id: The number drawn on the image, ``>= 1`` (0 means "none" in a reply).
        kind: What perception thinks it is, one of :data:`MARK_KINDS`.
        box_xyxy: Pixel box ``(x_min, y_min, x_max, y_max)`` in the observation's image.
        facts: JSON-ready measurements in named units, e.g. ``width_m``, ``distance_m``,
            ``depth_beyond_m`` (free depth seen past the opening's plane), ``dead_end_seen``.
        score: Perception's confidence in ``[0, 1]``.
        source: The grounder that proposed it.
    """

    id: int
    kind: str
    box_xyxy: tuple[float, float, float, float]
    facts: dict[str, Any] = field(default_factory=dict)
    score: float = 0.0
    source: str = ""

    def __post_init__(self) -> None:
        if int(self.id) < 1:
            raise ValueError(f"Mark.id must be >= 1 (0 means none), got {self.id}")
        if self.kind not in MARK_KINDS:
            raise ValueError(f"Mark.kind must be one of {', '.join(MARK_KINDS)}, got {self.kind!r}")
        x0, y0, x1, y1 = (float(v) for v in self.box_xyxy)
        if not (x0 < x1 and y0 < y1):
            raise ValueError(f"Mark.box_xyxy needs x0 < x1 and y0 < y1, got {self.box_xyxy}")
        object.__setattr__(self, "id", int(self.id))
        object.__setattr__(self, "box_xyxy", (x0, y0, x1, y1))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {
            "id": self.id,
            "kind": self.kind,
            "box_xyxy": list(self.box_xyxy),
            "facts": dict(self.facts),
            "score": self.score,
            "source": self.source,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Mark:
        """The inverse of :meth:`to_dict`."""
        return cls(
            int(d["id"]),
            str(d["kind"]),
            tuple(d["box_xyxy"]),  # type: ignore[arg-type]
            dict(d.get("facts", {})),
            float(d.get("score", 0.0)),
            str(d.get("source", "")),
        )


class ActionKind(str, enum.Enum):
    """The discrete action set every simulator accepts."""

    MOVE_FORWARD = "move_forward"
    MOVE_BACKWARD = "move_backward"
    TURN_LEFT = "turn_left"
    TURN_RIGHT = "turn_right"
    SET_TILT = "set_tilt"
    WAIT = "wait"
    STOP = "stop"


@dataclass(frozen=True)
class Action:
    """One command to the robot.

    Attributes:
        kind: What to do.
        amount: Metres for moves (>= 0), degrees for turns (>= 0), the absolute tilt in degrees
            for ``SET_TILT`` (negative looks down), seconds for ``WAIT``; ignored for ``STOP``.
    """

    kind: ActionKind
    amount: float = 0.0

    def __post_init__(self) -> None:
        if self.kind in _NON_NEGATIVE and self.amount < 0:
            raise ValueError(f"{self.kind.value} takes a non-negative amount, got {self.amount}")

    @classmethod
    def forward(cls, distance_m: float = 0.25) -> Action:
        """Move forward by ``distance_m``."""
        return cls(ActionKind.MOVE_FORWARD, distance_m)

    @classmethod
    def backward(cls, distance_m: float = 0.25) -> Action:
        """Move backward by ``distance_m``."""
        return cls(ActionKind.MOVE_BACKWARD, distance_m)

    @classmethod
    def turn(cls, angle_deg: float) -> Action:
        """Turn by a signed angle: positive is left (counter-clockwise)."""
        kind = ActionKind.TURN_LEFT if angle_deg >= 0 else ActionKind.TURN_RIGHT
        return cls(kind, abs(angle_deg))

    @classmethod
    def tilt(cls, tilt_deg: float) -> Action:
        """Set the absolute camera tilt (negative looks down)."""
        return cls(ActionKind.SET_TILT, tilt_deg)

    @classmethod
    def stop(cls) -> Action:
        """End the episode."""
        return cls(ActionKind.STOP, 0.0)

    @property
    def is_motion(self) -> bool:
        """True for actions that move or rotate the base."""
        return self.kind in _BASE_MOTION

    @property
    def signed_turn_deg(self) -> float:
        """The turn as a signed angle (left positive); 0 for other actions."""
        if self.kind is ActionKind.TURN_LEFT:
            return self.amount
        if self.kind is ActionKind.TURN_RIGHT:
            return -self.amount
        return 0.0

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {"kind": self.kind.value, "amount": self.amount}

    def __str__(self) -> str:
        return f"{self.kind.value}({self.amount:g})"


_NON_NEGATIVE = frozenset(
    {
        ActionKind.MOVE_FORWARD,
        ActionKind.MOVE_BACKWARD,
        ActionKind.TURN_LEFT,
        ActionKind.TURN_RIGHT,
        ActionKind.WAIT,
    }
)
_BASE_MOTION = frozenset(
    {ActionKind.MOVE_FORWARD, ActionKind.MOVE_BACKWARD, ActionKind.TURN_LEFT, ActionKind.TURN_RIGHT}
)


@dataclass(frozen=True)
class StepResult:
    """What ``Simulator.step`` returns.

    Attributes:
        observation: The observation after the action.
        collided: True if a move was blocked (or slid) because it would intersect geometry.
        terminated: True once a ``STOP`` action was executed.
        truncated: True if the simulator's own step limit was hit.
        info: Backend extras (JSON-ready), e.g. the distance actually moved.
    """

    observation: Observation
    collided: bool
    terminated: bool
    truncated: bool
    info: dict[str, Any] = field(default_factory=dict)
