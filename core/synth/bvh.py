"""A small BVH reader and writer with forward kinematics vectorised over frames.

BVH (Biovision Hierarchy) has two parts. HIERARCHY lists joints depth first; each has an OFFSET
from its parent (in the parent's frame) and CHANNELS: any of ``Xposition Yposition Zposition``
and ``Xrotation Yrotation Zrotation``, in any order. A joint without children ends in an
``End Site`` with an OFFSET and no channels. MOTION gives ``Frames:``, ``Frame Time:`` (seconds)
and one line of channel values per frame, in the order the channels appear in the hierarchy.

Conventions used here (those of the CMU conversions and of Blender's importer):

- a joint's local transform is ``T(offset + position channels) @ R``, where ``R`` is the product
  of the rotations in the order the channels list them (``Zrotation Yrotation Xrotation`` gives
  ``R = Rz @ Ry @ Rx``); rotations are in degrees, right-handed;
- ``world = parent_world @ local``; the root's parent is the identity;
- End Sites become joints named ``"<parent> End"`` (e.g. ``"Head End"``) with no channels.

Coordinates stay in the file's units and axes; :mod:`.motion` converts them to lampcap's world.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

_AXES = {"X": 0, "Y": 1, "Z": 2}


@dataclass(frozen=True)
class Joint:
    """One joint (or End Site) of a BVH hierarchy.

    Attributes
    ----------
    name:
        The joint's name; End Sites are named ``"<parent> End"``.
    parent:
        Index of the parent joint in :attr:`Bvh.joints`, -1 for the root.
    offset:
        Offset from the parent in the parent's frame (file units).
    channels:
        Channel names in file order, e.g. ``("Zrotation", "Yrotation", "Xrotation")``.
    column:
        Index of this joint's first channel in a MOTION line.
    """

    name: str
    parent: int
    offset: tuple[float, float, float]
    channels: tuple[str, ...]
    column: int

    @property
    def is_end_site(self) -> bool:
        """True for an End Site (a leaf without channels)."""
        return self.name.endswith(" End") and not self.channels


@dataclass(frozen=True)
class Bvh:
    """A parsed BVH file: its joints (parents before children) and its MOTION table.

    Attributes
    ----------
    joints:
        Joints and End Sites in file (depth-first) order.
    frame_time:
        Seconds per frame.
    motion:
        (F, C) float array of channel values, one row per frame.
    """

    joints: tuple[Joint, ...]
    frame_time: float
    motion: np.ndarray

    @property
    def fps(self) -> float:
        """Frames per second."""
        return 1.0 / self.frame_time

    @property
    def frame_count(self) -> int:
        """Number of frames of MOTION."""
        return int(self.motion.shape[0])

    @property
    def names(self) -> tuple[str, ...]:
        """Joint names in order."""
        return tuple(j.name for j in self.joints)

    def index(self, name: str) -> int:
        """Index of the joint called `name` (raises KeyError with the known names)."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no joint {name!r} in BVH; joints: {', '.join(self.names)}") from None


def parse_bvh(text: str) -> Bvh:
    """Parse the text of a BVH file.

    Parameters
    ----------
    text:
        The whole file. Whitespace and line endings are free (files mixing CRLF and LF, or
        without indentation, parse the same).

    Returns
    -------
    Bvh
        The hierarchy and the motion table.

    Raises
    ------
    ValueError
        If the file is not BVH, or MOTION lines do not have one value per channel.
    """
    head, sep, tail = text.partition("MOTION")
    if not sep or "HIERARCHY" not in head:
        raise ValueError("not a BVH file: expected HIERARCHY ... MOTION")
    joints = _parse_hierarchy(head.split()[1:])
    n_channels = sum(len(j.channels) for j in joints)
    lines = tail.strip().splitlines()
    frames = int(lines[0].split(":")[1])
    frame_time = float(lines[1].split(":")[1])
    values = np.array(" ".join(lines[2:2 + frames]).split(), dtype=float)
    if values.size != frames * n_channels:
        raise ValueError(f"BVH MOTION has {values.size} values; expected {frames} frames x "
                         f"{n_channels} channels")
    return Bvh(tuple(joints), frame_time, values.reshape(frames, n_channels))


def _parse_hierarchy(tokens: list[str]) -> list[Joint]:
    joints: list[Joint] = []
    stack: list[int] = []       # indices of open joints
    column = 0
    i = 0
    while i < len(tokens):
        tok = tokens[i]
        if tok in ("ROOT", "JOINT") or (tok == "End" and tokens[i + 1] == "Site"):
            parent = stack[-1] if stack else -1
            name = joints[parent].name + " End" if tok == "End" else tokens[i + 1]
            joints.append(Joint(name, parent, (0.0, 0.0, 0.0), (), column))
            stack.append(len(joints) - 1)
            i += 2
        elif tok == "OFFSET":
            offset = tuple(float(v) for v in tokens[i + 1:i + 4])
            joints[stack[-1]] = _replace(joints[stack[-1]], offset=offset)
            i += 4
        elif tok == "CHANNELS":
            n = int(tokens[i + 1])
            channels = tuple(tokens[i + 2:i + 2 + n])
            joints[stack[-1]] = _replace(joints[stack[-1]], channels=channels, column=column)
            column += n
            i += 2 + n
        elif tok == "}":
            stack.pop()
            i += 1
        elif tok == "{":
            i += 1
        else:
            raise ValueError(f"unexpected token {tok!r} in BVH HIERARCHY")
    return joints


def _replace(joint: Joint, **changes) -> Joint:
    return Joint(**{**joint.__dict__, **changes})


def read_bvh(path: str | Path) -> Bvh:
    """Read a BVH file (see :func:`parse_bvh`)."""
    return parse_bvh(Path(path).read_text())


def write_bvh(bvh: Bvh, path: str | Path, frames: slice | np.ndarray | None = None) -> None:
    """Write `bvh` (optionally only some `frames`) as a BVH file.

    Parameters
    ----------
    bvh:
        What to write.
    path:
        Destination file.
    frames:
        Rows of the motion table to keep (a slice or index array); None keeps all. To
        downsample keep every k-th frame: the frame time is multiplied by the step of a slice.
    """
    motion = bvh.motion if frames is None else bvh.motion[frames]
    step = (frames.step or 1) if isinstance(frames, slice) else 1
    lines = ["HIERARCHY"]
    children: dict[int, list[int]] = {}
    for k, j in enumerate(bvh.joints):
        children.setdefault(j.parent, []).append(k)

    def emit(k: int, depth: int) -> None:
        j, pad = bvh.joints[k], "\t" * depth
        kind = "ROOT " + j.name if j.parent < 0 else "JOINT " + j.name
        lines.append(pad + ("End Site" if j.is_end_site else kind))
        lines.append(pad + "{")
        lines.append(pad + "\tOFFSET " + " ".join(f"{v:.5f}" for v in j.offset))
        if j.channels:
            lines.append(pad + f"\tCHANNELS {len(j.channels)} " + " ".join(j.channels))
        for c in children.get(k, []):
            emit(c, depth + 1)
        lines.append(pad + "}")

    for root in children[-1]:
        emit(root, 0)
    lines += ["MOTION", f"Frames: {len(motion)}", f"Frame Time: {bvh.frame_time * step:.7f}"]
    lines += [" ".join(f"{v:.4f}" for v in row) for row in motion]
    Path(path).write_text("\n".join(lines) + "\n")


def rotation_matrices(angles_deg: np.ndarray, axes: str) -> np.ndarray:
    """Compose rotations about fixed axes in the given order, vectorised over leading dims.

    Parameters
    ----------
    angles_deg:
        (..., n) angles in degrees, one per letter of `axes`.
    axes:
        n axis letters in channel order, e.g. ``"ZYX"``; the result is ``R_Z @ R_Y @ R_X``.

    Returns
    -------
    numpy.ndarray
        (..., 3, 3) rotation matrices.
    """
    angles = np.radians(np.asarray(angles_deg, dtype=float))
    out = np.broadcast_to(np.eye(3), angles.shape[:-1] + (3, 3)).copy()
    for k, axis in enumerate(axes):
        out = out @ _axis_rotation(angles[..., k], _AXES[axis])
    return out


def _axis_rotation(theta: np.ndarray, axis: int) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    m = np.zeros(theta.shape + (3, 3))
    i, j = [a for a in range(3) if a != axis]
    m[..., axis, axis] = 1.0
    m[..., i, i] = c
    m[..., j, j] = c
    m[..., i, j] = -s if axis != 1 else s
    m[..., j, i] = s if axis != 1 else -s
    return m


def forward_kinematics(bvh: Bvh, frames: slice | np.ndarray | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
    """World positions and orientations of every joint and End Site.

    Parameters
    ----------
    bvh:
        The parsed file.
    frames:
        Rows of the motion table to evaluate (slice or index array); None evaluates all.

    Returns
    -------
    positions:
        (F, J, 3) world positions in file units and axes, J = ``len(bvh.joints)``.
    rotations:
        (F, J, 3, 3) world orientation of each joint's frame (End Sites take their parent's).
    """
    motion = bvh.motion if frames is None else bvh.motion[frames]
    n = len(motion)
    positions = np.zeros((n, len(bvh.joints), 3))
    rotations = np.zeros((n, len(bvh.joints), 3, 3))
    for k, joint in enumerate(bvh.joints):
        local_t, local_r = _local_transform(joint, motion)
        if joint.parent < 0:
            positions[:, k], rotations[:, k] = local_t, local_r
        else:
            parent_r = rotations[:, joint.parent]
            positions[:, k] = positions[:, joint.parent] + np.einsum("fij,fj->fi", parent_r,
                                                                     local_t)
            rotations[:, k] = parent_r @ local_r
    return positions, rotations


def _local_transform(joint: Joint, motion: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = len(motion)
    translation = np.broadcast_to(np.asarray(joint.offset), (n, 3)).copy()
    rot_cols, rot_axes = [], ""
    for c, channel in enumerate(joint.channels):
        axis, kind = channel[0].upper(), channel[1:].lower()
        if kind == "position":
            translation[:, _AXES[axis]] += motion[:, joint.column + c]
        elif kind == "rotation":
            rot_cols.append(joint.column + c)
            rot_axes += axis
        else:
            raise ValueError(f"unknown BVH channel {channel!r} on joint {joint.name!r}")
    rotation = rotation_matrices(motion[:, rot_cols], rot_axes)
    return translation, rotation
