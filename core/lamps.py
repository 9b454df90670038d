"""Domain tables: lamps, default palette, bones, rotation axes and what each view sees.

These names, numbers and frames are promised to users (DESIGN.md); everything else reads them here.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: The 15 lamps in the paper's numbering (index 0 is the paper's lamp 1).
LAMPS: tuple[str, ...] = (
    "head", "neck", "shoulder.R", "shoulder.L", "elbow.R", "elbow.L", "wrist.R", "wrist.L",
    "waist", "hip.R", "hip.L", "knee.R", "knee.L", "ankle.R", "ankle.L",
)
LAMP_INDEX: dict[str, int] = {name: i for i, name in enumerate(LAMPS)}

#: Default palette: HSV hue in degrees per lamp. Left/right partners are 180 degrees apart so lamps
#: overlapping in a side view split cleanly; neighbours along a limb differ by >= 45 degrees.
DEFAULT_PALETTE: dict[str, float] = {
    "head": 0.0, "neck": 180.0, "shoulder.R": 90.0, "shoulder.L": 270.0,
    "elbow.R": 45.0, "elbow.L": 225.0, "wrist.R": 135.0, "wrist.L": 315.0,
    "waist": 0.0, "hip.R": 225.0, "hip.L": 45.0, "knee.R": 315.0, "knee.L": 135.0,
    "ankle.R": 90.0, "ankle.L": 270.0,
}

#: A point of the body: a lamp name, or "hips_mid" (the midpoint of hip.R and hip.L).
HIPS_MID = "hips_mid"


class Bone(NamedTuple):
    """One bone of the 13-bone armature: it runs from `head` to `tail` (lamp names or HIPS_MID)."""

    name: str
    head: str
    tail: str
    parent: str | None


#: The 13 bones, parents before children. pelvis is the root.
BONES: tuple[Bone, ...] = (
    Bone("pelvis", "waist", HIPS_MID, None),
    Bone("spine", "waist", "neck", "pelvis"),
    Bone("head", "neck", "head", "spine"),
    Bone("shoulder.R", "neck", "shoulder.R", "spine"),
    Bone("shoulder.L", "neck", "shoulder.L", "spine"),
    Bone("upper_arm.R", "shoulder.R", "elbow.R", "shoulder.R"),
    Bone("upper_arm.L", "shoulder.L", "elbow.L", "shoulder.L"),
    Bone("forearm.R", "elbow.R", "wrist.R", "upper_arm.R"),
    Bone("forearm.L", "elbow.L", "wrist.L", "upper_arm.L"),
    Bone("thigh.R", "hip.R", "knee.R", "pelvis"),
    Bone("thigh.L", "hip.L", "knee.L", "pelvis"),
    Bone("shin.R", "knee.R", "ankle.R", "thigh.R"),
    Bone("shin.L", "knee.L", "ankle.L", "thigh.L"),
)
BONE_INDEX: dict[str, int] = {b.name: i for i, b in enumerate(BONES)}


class Segment(NamedTuple):
    """A body part between two lamps that rotates about `axis` (paper 3.9, Fig. 7)."""

    name: str
    axis: str
    child: str


#: Segments joined lamp to lamp, parents before children: the paper's rotating parts (head about
#: the neck, torso about the waist, arms and legs about their upper joint) plus the shoulder and hip
#: offsets that carry the limbs.
SEGMENTS: tuple[Segment, ...] = (
    Segment("torso", "waist", "neck"),
    Segment("head", "neck", "head"),
    Segment("shoulder.R", "neck", "shoulder.R"),
    Segment("shoulder.L", "neck", "shoulder.L"),
    Segment("upper_arm.R", "shoulder.R", "elbow.R"),
    Segment("upper_arm.L", "shoulder.L", "elbow.L"),
    Segment("forearm.R", "elbow.R", "wrist.R"),
    Segment("forearm.L", "elbow.L", "wrist.L"),
    Segment("hip.R", "waist", "hip.R"),
    Segment("hip.L", "waist", "hip.L"),
    Segment("thigh.R", "hip.R", "knee.R"),
    Segment("thigh.L", "hip.L", "knee.L"),
    Segment("shin.R", "knee.R", "ankle.R"),
    Segment("shin.L", "knee.L", "ankle.L"),
)
#: Index of each segment in SEGMENTS, by name.
SEGMENT_INDEX: dict[str, int] = {s.name: i for i, s in enumerate(SEGMENTS)}
#: Each segment's axis lamp and child lamp, as lamp indices (arrays in the order of SEGMENTS).
AXES: np.ndarray = np.array([LAMP_INDEX[s.axis] for s in SEGMENTS])
CHILDREN: np.ndarray = np.array([LAMP_INDEX[s.child] for s in SEGMENTS])

#: Typical length of each segment (order of SEGMENTS) as a share of the head-to-ankles span of a
#: standing body: how far from its axis a lamp can be, in any view.
SEGMENT_SHARE: tuple[float, ...] = (0.33, 0.14, 0.12, 0.12, 0.19, 0.19, 0.17, 0.17, 0.10, 0.10,
                                    0.27, 0.27, 0.27, 0.27)

#: The lamps the rigid trunk carries; the others ride the limbs (elbows, wrists, knees, ankles).
TRUNK_LAMPS: tuple[str, ...] = ("head", "neck", "shoulder.R", "shoulder.L", "waist", "hip.R",
                                "hip.L")


def mirror_name(name: str) -> str | None:
    """The lamp or segment on the body's other side (shoulder.R -> shoulder.L); None for one on
    the centre line."""
    if name.endswith((".R", ".L")):
        return name[:-1] + ("L" if name.endswith(".R") else "R")
    return None


VIEWS: tuple[str, ...] = ("front", "left", "right")
#: The lamps on the body's centre line.
CENTRE: tuple[str, ...] = ("head", "neck", "waist")
_RIGHT = tuple(n for n in LAMPS if n.endswith(".R"))
_LEFT = tuple(n for n in LAMPS if n.endswith(".L"))

#: Lamps each view is expected to see in its first (standing) frame. A side view sees the head,
#: the waist and its own side; the far side's lamps are hidden by the body or overlap their
#: partners, and the neck lamp often hides behind the near shoulder. Lamps outside this list are
#: identified too when they show.
EXPECTED_VISIBLE: dict[str, tuple[str, ...]] = {
    "front": LAMPS,
    "left": tuple(n for n in LAMPS if n in ("head", "waist") or n in _LEFT),
    "right": tuple(n for n in LAMPS if n in ("head", "waist") or n in _RIGHT),
}
#: Lamps both the front and a side view can show: what synchronisation compares.
SHARED_WITH_FRONT: dict[str, tuple[str, ...]] = {
    "left": tuple(n for n in LAMPS if n in CENTRE or n in _LEFT),
    "right": tuple(n for n in LAMPS if n in CENTRE or n in _RIGHT),
}

#: Which side view reads a lamp's forward-back motion best.
SIDE_VIEW_OF: dict[str, str] = {
    **{n: "left" for n in _LEFT}, **{n: "right" for n in _RIGHT}, **{n: "right" for n in CENTRE},
}

#: Track states, stored as small integers in arrays and written as these words.
STATES: tuple[str, ...] = ("measured", "split", "predicted", "interpolated", "missing")
MEASURED, SPLIT, PREDICTED, INTERPOLATED, MISSING = range(5)
