"""Lamp trajectories from a BVH performance, in lampcap's world frame.

The world frame is Blender's: metres, Z up, the subject faces -Y, +X is the subject's left.
A :class:`Motion` holds the 15 lamps (order of ``core.lamps.LAMPS``) at the BVH's frame rate,
with time 0 at the first frame used; :func:`lamp_positions_at` samples it at any times, so a take
can play the performance at its own (warped) pace.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..lamps import AXES, CHILDREN, LAMPS
from .bvh import Bvh, forward_kinematics

#: BVH joint of each lamp (except the waist, which sits on a belt above the hips), per skeleton
#: of the CMU conversions (DESIGN.md, "Test data").
CMU_LAMP_JOINTS: dict[str, dict[str, str]] = {
    "cmu_motionbuilder": {  # e.g. 13_29.bvh
        "head": "Head End", "neck": "Neck1",
        "shoulder.R": "RightArm", "shoulder.L": "LeftArm",
        "elbow.R": "RightForeArm", "elbow.L": "LeftForeArm",
        "wrist.R": "RightHand", "wrist.L": "LeftHand",
        "hip.R": "RightUpLeg", "hip.L": "LeftUpLeg",
        "knee.R": "RightLeg", "knee.L": "LeftLeg",
        "ankle.R": "RightFoot", "ankle.L": "LeftFoot",
    },
    "cmu_3dsmax": {  # e.g. 131_01.bvh
        "head": "Head End", "neck": "Neck",
        "shoulder.R": "RightShoulder", "shoulder.L": "LeftShoulder",
        "elbow.R": "RightElbow", "elbow.L": "LeftElbow",
        "wrist.R": "RightWrist", "wrist.L": "LeftWrist",
        "hip.R": "RightHip", "hip.L": "LeftHip",
        "knee.R": "RightKnee", "knee.L": "LeftKnee",
        "ankle.R": "RightAnkle", "ankle.L": "LeftAnkle",
    },
}

#: Metres per unit of the CMU conversions by cgspeed (both 13_29 and 131_01; see make_sample.py).
CMU_UNIT_M = 0.056444

#: BVH (Y up, subject facing +Z, +X the subject's left) to world (Z up, facing -Y, +X left).
_BVH_TO_WORLD = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class Motion:
    """Lamp positions of a performance sampled at a fixed rate.

    Attributes
    ----------
    fps:
        Samples per second.
    lamps:
        (F, 15, 3) world positions in metres; sample k is at time k / fps seconds.
    """

    fps: float
    lamps: np.ndarray

    @property
    def duration(self) -> float:
        """Seconds from the first to the last sample."""
        return (len(self.lamps) - 1) / self.fps


def lamp_joint_map(bvh: Bvh) -> dict[str, str]:
    """The first table of :data:`CMU_LAMP_JOINTS` whose joints all exist in `bvh`.

    Raises
    ------
    KeyError
        If no table fits the skeleton.
    """
    names = set(bvh.names)
    for table in CMU_LAMP_JOINTS.values():
        if names.issuperset(table.values()):
            return table
    raise KeyError("no lamp mapping fits this BVH skeleton; pass joint_map explicitly")


def motion_from_bvh(bvh: Bvh, start_s: float = 0.0, end_s: float | None = None, *,
                    unit_m: float = CMU_UNIT_M, joint_map: dict[str, str] | None = None,
                    belt_height_m: float = 0.10, neck_forward_m: float = 0.05,
                    ankle_height_m: float = 0.08) -> Motion:
    """Lamp trajectories of a stretch of a BVH performance, placed in the world frame.

    Parameters
    ----------
    bvh:
        The performance (Y up, the subject's left at +X when facing +Z, as the CMU files).
    start_s, end_s:
        The stretch to use, in seconds of the file (end None: to the last frame). Its first frame
        becomes time 0.
    unit_m:
        Metres per BVH unit.
    joint_map:
        BVH joint of every lamp but the waist; default :func:`lamp_joint_map`.
    belt_height_m:
        The waist lamp sits this far above the hip joints' midpoint, along the pelvis' up axis
        (the root joint's +Y), like a lamp on a belt.
    neck_forward_m:
        The neck lamp is worn on the throat, this far in front of the neck joint (along the
        joint's forward axis, +Z in the BVH). The CMU neck joint is level with the shoulder
        joints, so a lamp at the joint itself would sit exactly on the near shoulder's lamp in a
        side view and no hue split could part them.
    ankle_height_m:
        Height of the ankle joint above the sole: the floor (Z = 0) is this far below the lowest
        ankle of the whole stretch.

    Returns
    -------
    Motion
        At the BVH's frame rate. At the first frame the hip R->L vector points along +X (the
        subject faces the front camera, -Y) and the hips' midpoint is at X = Y = 0.
    """
    first = int(round(start_s * bvh.fps))
    last = bvh.frame_count if end_s is None else int(round(end_s * bvh.fps)) + 1
    if not 0 <= first < last <= bvh.frame_count:
        raise ValueError(f"stretch {start_s}-{end_s} s is outside the BVH's "
                         f"{bvh.frame_count / bvh.fps:.2f} s")
    joint_map = joint_map or lamp_joint_map(bvh)
    positions, rotations = forward_kinematics(bvh, slice(first, last))
    lamps = np.empty((last - first, len(LAMPS), 3))
    for i, name in enumerate(LAMPS):
        if name != "waist":
            lamps[:, i] = positions[:, bvh.index(joint_map[name])]
    hips = 0.5 * (lamps[:, LAMPS.index("hip.R")] + lamps[:, LAMPS.index("hip.L")])
    root = next(k for k, j in enumerate(bvh.joints) if j.parent < 0)
    lamps[:, LAMPS.index("waist")] = hips + belt_height_m / unit_m * rotations[:, root, :, 1]
    neck = bvh.index(joint_map["neck"])
    lamps[:, LAMPS.index("neck")] += neck_forward_m / unit_m * rotations[:, neck, :, 2]
    return Motion(bvh.fps, _place(lamps @ _BVH_TO_WORLD.T * unit_m, ankle_height_m))


def _place(lamps: np.ndarray, ankle_height_m: float) -> np.ndarray:
    """Turn about Z to face -Y at frame 0, centre the hips at X=Y=0, put the floor at Z=0."""
    across = lamps[0, LAMPS.index("hip.L")] - lamps[0, LAMPS.index("hip.R")]
    heading = np.arctan2(across[1], across[0])
    c, s = np.cos(-heading), np.sin(-heading)
    turned = lamps @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T
    hips = 0.5 * (turned[0, LAMPS.index("hip.R")] + turned[0, LAMPS.index("hip.L")])
    ankles = turned[:, [LAMPS.index("ankle.R"), LAMPS.index("ankle.L")], 2]
    return turned - np.array([hips[0], hips[1], ankles.min() - ankle_height_m])


def lamp_positions_at(motion: Motion, times_s: np.ndarray) -> np.ndarray:
    """Lamp positions at arbitrary performance times, by linear interpolation.

    Parameters
    ----------
    motion:
        The performance.
    times_s:
        (N,) performance times in seconds; times outside [0, duration] hold the end poses.

    Returns
    -------
    numpy.ndarray
        (N, 15, 3) world positions in metres.
    """
    last = len(motion.lamps) - 1
    u = np.clip(np.asarray(times_s, dtype=float) * motion.fps, 0.0, last)
    k = np.minimum(u.astype(int), max(last - 1, 0))
    w = (u - k)[:, None, None]
    return (1.0 - w) * motion.lamps[k] + w * motion.lamps[np.minimum(k + 1, last)]


def calibration_pose(lamps: np.ndarray, arm_angle_deg: float = 60.0) -> np.ndarray:
    """The pose a performer holds at the start of every take: standing straight, arms out.

    From one frame of lamps (15, 3): the trunk, head, shoulders and hips stay; each arm hangs
    straight in the frontal plane at `arm_angle_deg` from vertical (60: 30 degrees below the
    horizontal, so no arm lamp lies in front of another in a side view); each leg hangs straight
    down from its hip. Segment lengths are kept and the ankles stay at the frame's lowest
    ankle height.
    """
    pose = np.array(lamps, dtype=float)
    index = LAMPS.index
    angle = np.radians(arm_angle_deg)
    for side, sign in (("R", -1.0), ("L", 1.0)):
        shoulder, elbow, wrist = (index(f"{j}.{side}") for j in ("shoulder", "elbow", "wrist"))
        down_out = np.array([sign * np.sin(angle), 0.0, -np.cos(angle)])
        upper = np.linalg.norm(lamps[elbow] - lamps[shoulder])
        fore = np.linalg.norm(lamps[wrist] - lamps[elbow])
        pose[elbow] = pose[shoulder] + upper * down_out
        pose[wrist] = pose[elbow] + fore * down_out
        hip, knee, ankle = (index(f"{j}.{side}") for j in ("hip", "knee", "ankle"))
        thigh = np.linalg.norm(lamps[knee] - lamps[hip])
        shin = np.linalg.norm(lamps[ankle] - lamps[knee])
        pose[knee] = pose[hip] - [0.0, 0.0, thigh]
        pose[ankle] = pose[knee] - [0.0, 0.0, shin]
    floor = lamps[[index("ankle.R"), index("ankle.L")], 2].min()
    pose[:, 2] += floor - pose[[index("ankle.R"), index("ankle.L")], 2].min()
    return pose


def with_calibration(motion: Motion, blend_s: float = 0.6, arm_angle_deg: float = 60.0) -> Motion:
    """The motion preceded by the calibration pose, easing into the first frame over blend_s.

    A take's lead-in then holds the calibration pose (performance time 0), which is what lampcap
    identifies the lamps in and measures base sizes from (paper 3.6, 3.7). The ease is a blend of
    lamp positions, which shortens a limb as it swings (by up to a fifth): the old benchmark set
    and the committed sample were made so and are kept as made; the harder set eases with
    :func:`ease_from`, which keeps every length.
    """
    start = calibration_pose(motion.lamps[0], arm_angle_deg)
    ease = _smoothstep(blend_s, motion.fps)[:, None, None]
    blend = (1.0 - ease) * start + ease * motion.lamps[0]
    return Motion(motion.fps, np.concatenate([blend, motion.lamps]))


def _smoothstep(blend_s: float, fps: float) -> np.ndarray:
    """(n,) an ease from 0 toward 1 over blend_s, one value a frame (at least one frame)."""
    n = max(int(round(blend_s * fps)), 1)
    s = np.arange(n) / n
    return s * s * (3.0 - 2.0 * s)


def ease_from(start: np.ndarray, motion: Motion, blend_s: float) -> Motion:
    """The motion preceded by the pose `start` (15, 3), easing into its first frame over blend_s
    (a smoothstep). Each segment turns from its start direction to its first frame's and its
    length eases between the two poses' (the same where both are one performer's), so no bone
    shrinks on the way, as it would in a blend of lamp positions."""
    ease = _smoothstep(blend_s, motion.fps)[:, None]
    end = motion.lamps[0]
    blend = (1.0 - ease[:, :, None]) * start + ease[:, :, None] * end
    eased = blend.copy()
    for axis, child in zip(AXES, CHILDREN):
        length = ((1.0 - ease) * np.linalg.norm(start[child] - start[axis])
                  + ease * np.linalg.norm(end[child] - end[axis]))
        toward = blend[:, child] - blend[:, axis]
        norm = np.linalg.norm(toward, axis=1, keepdims=True)
        last = end[child] - end[axis]
        unit = np.where(norm > 1e-9, toward / np.maximum(norm, 1e-12),
                        last / max(np.linalg.norm(last), 1e-12))
        eased[:, child] = eased[:, axis] + length * unit
    return Motion(motion.fps, np.concatenate([eased, motion.lamps]))
