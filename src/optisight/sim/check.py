"""``check_simulator``: a contract test any :class:`~optisight.sim.base.Simulator` must pass.

Like Gymnasium's ``check_env``, it drives a backend through a short, fixed action sequence and
raises :class:`AssertionError` (with a message saying what is wrong) on the first violation::

    from optisight.sim.check import check_simulator
    check_simulator(MujocoSimulator(scenario, SimConfig(width=160, height=120)))

The simulator is closed at the end (and must tolerate a second ``close()``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from optisight.geometry.camera import T_world_camera_from_pose, wrap_angle
from optisight.sim.base import Simulator
from optisight.types import Action, ActionKind, Observation, StepResult

_ATOL_M = 1e-6
_ATOL_RAD = 1e-9


def check_simulator(sim: Simulator, seed: int = 0) -> None:
    """Check that ``sim`` follows the simulator protocol; closes it afterwards.

    Checks: protocol attributes; observation shapes, dtypes and value ranges; intrinsics
    consistent with the image and config; ``T_world_camera`` rigid and equal to the pose + tilt
    geometry; reset determinism (same seed, same observation); a 10 deg turn changes the yaw by
    exactly 10 deg in place; ``SET_TILT`` changes the extrinsics as expected; a free forward
    move changes the position by the commanded distance along the heading; a blocked move is
    flagged and counted; time advances; ``STOP`` terminates; ``close()`` is idempotent.

    Args:
        sim: The simulator under test (freshly constructed).
        seed: The run seed to reset with.

    Raises:
        AssertionError: The first violated rule, with a message naming it.
    """
    try:
        _check(sim, seed)
    finally:
        sim.close()
    sim.close()  # a second close must be harmless


def _check(sim: Simulator, seed: int) -> None:
    _expect(isinstance(sim, Simulator), f"{type(sim).__name__} lacks Simulator protocol members")
    obs, info = sim.reset(seed=seed)
    _expect(isinstance(info, dict), f"reset() must return (Observation, dict), got info={info!r}")
    check_observation(sim, obs)
    _expect(obs.step == 0 and obs.time_s == 0.0, "reset() must start at step 0, time 0")
    _expect(sim.collision_count == 0, "collision_count must be 0 after reset()")
    _expect(obs.pose == sim.pose, "observation.pose must equal sim.pose")

    again, _ = sim.reset(seed=seed)
    _expect(
        again.pose == obs.pose, f"reset(seed={seed}) twice gave poses {obs.pose} and {again.pose}"
    )
    _expect(np.array_equal(again.rgb, obs.rgb), f"reset(seed={seed}) twice gave different RGB")
    _expect(
        np.array_equal(again.depth_m, obs.depth_m, equal_nan=True),
        f"reset(seed={seed}) twice gave different depth",
    )

    prev = again
    res = _step(sim, Action.turn(10.0), prev)
    turned = float(wrap_angle(res.observation.pose.yaw_rad - prev.pose.yaw_rad))
    _expect(
        abs(turned - math.radians(10.0)) < _ATOL_RAD,
        f"TURN_LEFT 10 deg changed yaw by {math.degrees(turned):.9f} deg",
    )
    _expect(
        np.allclose(res.observation.pose.xy, prev.pose.xy, atol=_ATOL_M) and not res.collided,
        "a turn in place must not move or collide",
    )
    prev = res.observation
    res = _step(sim, Action.turn(-10.0), prev)
    turned = float(wrap_angle(res.observation.pose.yaw_rad - prev.pose.yaw_rad))
    _expect(abs(turned + math.radians(10.0)) < _ATOL_RAD, "TURN_RIGHT 10 deg must turn by -10 deg")
    prev = res.observation

    res = _step(sim, Action.tilt(-40.0), prev)
    o = res.observation
    _expect(
        abs(o.camera_tilt_rad - math.radians(-40.0)) < _ATOL_RAD, "SET_TILT -40 was not applied"
    )
    axis = o.T_world_camera[:3, 2]
    _expect(
        abs(axis[2] + math.sin(math.radians(40.0))) < 1e-6,
        f"at tilt -40 deg the optical axis must point down by 40 deg, got z={axis[2]:.6f}",
    )
    already = abs(prev.camera_tilt_rad - math.radians(-40.0)) < _ATOL_RAD  # e.g. a -40 start
    _expect(already or o.time_s > prev.time_s, "SET_TILT must advance time")
    prev = o
    res = _step(sim, Action.tilt(0.0), prev)
    prev = res.observation

    prev = _check_free_move(sim, prev)

    res = _step(sim, Action(ActionKind.WAIT, 0.5), prev)
    _expect(
        abs(res.observation.time_s - prev.time_s - 0.5) < 1e-9, "WAIT 0.5 s must advance time 0.5 s"
    )
    _expect(res.observation.pose == prev.pose, "WAIT must not move the robot")
    res = _step(sim, Action.stop(), res.observation)
    _expect(res.terminated, "STOP must set terminated=True")


def _check_free_move(sim: Simulator, prev: Observation) -> Observation:
    """Find a heading with free space and check the move distance; check blocked moves count."""
    for _ in range(8):
        before = sim.collision_count
        res = _step(sim, Action.forward(0.1), prev)
        o = res.observation
        if not res.collided:
            moved = o.pose.xy - prev.pose.xy
            heading = np.array([math.cos(prev.pose.yaw_rad), math.sin(prev.pose.yaw_rad)])
            _expect(
                abs(float(np.linalg.norm(moved)) - 0.1) < 1e-6,
                f"a free forward move of 0.1 m moved {np.linalg.norm(moved):.6f} m",
            )
            _expect(
                float(np.dot(moved, heading)) > 0.1 - 1e-6, "forward must move along the heading"
            )
            _expect(o.time_s > prev.time_s, "a move must advance time")
            back = _step(sim, Action.backward(0.1), o)
            _expect(
                np.allclose(back.observation.pose.xy, prev.pose.xy, atol=1e-6) or back.collided,
                "backward 0.1 m must undo forward 0.1 m on a free path",
            )
            return back.observation
        _expect(sim.collision_count == before + 1, "a collided move must increment collision_count")
        prev = _step(sim, Action.turn(45.0), o).observation
    raise AssertionError("no heading with 0.1 m of free space found around the start pose")


def _step(sim: Simulator, action: Action, prev: Observation) -> StepResult:
    res = sim.step(action)
    _expect(isinstance(res, StepResult), f"step() must return StepResult, got {type(res).__name__}")
    _expect(isinstance(res.info, dict), "StepResult.info must be a dict")
    check_observation(sim, res.observation)
    _expect(res.observation.step == prev.step + 1, f"{action}: step counter must increase by 1")
    _expect(res.observation.time_s >= prev.time_s, f"{action}: time must not go backwards")
    return res


def check_observation(sim: Simulator, obs: Any) -> None:
    """Check one observation against the simulator's config (shapes, ranges, extrinsics)."""
    cfg = sim.config
    _expect(isinstance(obs, Observation), f"expected an Observation, got {type(obs).__name__}")
    h, w = cfg.height, cfg.width
    _expect(obs.rgb.shape == (h, w, 3) and obs.rgb.dtype == np.uint8, "rgb must be (H, W, 3) uint8")
    _expect(
        obs.depth_m.shape == (h, w) and obs.depth_m.dtype == np.float32,
        "depth must be (H, W) float32",
    )
    _expect(not np.isnan(obs.depth_m).any(), "depth must not contain NaN (use inf for no hit)")
    _expect(bool((obs.depth_m > 0).all()), "depth must be positive (inf for no hit)")
    finite = obs.depth_m[np.isfinite(obs.depth_m)]
    _expect(
        finite.size == 0 or float(finite.max()) <= cfg.depth_far_m,
        f"depth beyond depth_far_m={cfg.depth_far_m} must be inf",
    )
    k = obs.intrinsics
    _expect((k.width, k.height) == (w, h), f"intrinsics are {k.width}x{k.height}, image is {w}x{h}")
    _expect(
        0 <= k.cx <= w - 1 and 0 <= k.cy <= h - 1 and k.fx > 0 and k.fy > 0, f"bad intrinsics {k}"
    )
    _expect(
        abs(k.hfov_deg - cfg.hfov_deg) < 1e-6,
        f"intrinsics hfov {k.hfov_deg} != config {cfg.hfov_deg}",
    )
    T = np.asarray(obs.T_world_camera, dtype=float)
    R = T[:3, :3]
    _expect(np.allclose(T[3], [0, 0, 0, 1]), "T_world_camera last row must be [0, 0, 0, 1]")
    _expect(
        np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0,
        "T_world_camera must be rigid",
    )
    want = T_world_camera_from_pose(
        obs.pose, cfg.camera_height_m, obs.camera_tilt_rad, cfg.camera_forward_m
    )
    _expect(
        np.allclose(T, want, atol=1e-6),
        "T_world_camera differs from geometry.camera.T_world_camera_from_pose(pose, tilt)",
    )
    gt = obs.ground_truth
    if gt is not None:
        _expect(gt.instance_ids.shape == (h, w), "ground_truth.instance_ids must be (H, W)")
        ids = set(np.unique(gt.instance_ids).tolist()) - {-1}
        missing = ids - set(gt.instances)
        _expect(not missing, f"instance ids {sorted(missing)} are missing from the label table")


def _expect(ok: bool, message: str) -> None:
    if not ok:
        raise AssertionError(f"check_simulator: {message}")
