"""Plain typed values that flow through the capture chain."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class VideoInfo:
    """What a take's file says about itself, as a player shows it (files.video.read_info).

    width and height are the upright picture's (rotation, the file's clockwise display turn in
    degrees, applied). frame_count is what the container announces; a damaged file decodes
    fewer. variable_rate is True where the file's frame times are uneven: fps is then their
    average, and the frames are read resampled to it.
    """

    path: str
    fps: float
    width: int
    height: int
    frame_count: int
    variable_rate: bool = False
    rotation: int = 0


@dataclass(frozen=True)
class Detection:
    """Lamp candidates found in one frame: one row per candidate.

    xy are pixel centroids (origin at the centre of the top-left pixel, x right, y down), area in
    pixels, hue in degrees (NaN where the blob shows no saturated pixel), split True where the
    centroid came from splitting a blob of overlapping lamps by hue.
    """

    xy: np.ndarray      # (n, 2) float
    area: np.ndarray    # (n,) float
    hue: np.ndarray     # (n,) float degrees
    split: np.ndarray   # (n,) bool

    def subset(self, index: np.ndarray) -> "Detection":
        """The candidates at index (integer indices or a bool per candidate)."""
        return Detection(xy=self.xy[index], area=self.area[index], hue=self.hue[index],
                         split=self.split[index])


@dataclass(frozen=True)
class Track:
    """Identified lamp positions of one take: per frame and lamp (order of lamps.LAMPS).

    hue is each lamp's colour as calibrated from the first frame: its measured hue there, or the
    palette's for a lamp not seen in it. confidence is 1 for a lamp measured exactly where and in
    the colour expected, lower for split, re-acquired, predicted and interpolated points, 0 where
    missing (core.track). window is the half-side of the square each lamp was searched for in.
    area is the pixel area of the blob each lamp was matched to (a lamp nearer the camera looks
    larger and brighter, so its thresholded blob is larger); NaN where the lamp was not measured
    (predicted, interpolated, missing), and None for tracks cached before it was kept.
    identified is the frame where each lamp was identified (the opening's frame for the lamps
    identified there, else the first frame the tracker found it in; -1: never), None for tracks
    cached before it was kept. warnings are things about the take the user should know.
    """

    view: str
    info: VideoInfo
    xy: np.ndarray      # (F, 15, 2) float pixels; NaN where missing
    state: np.ndarray   # (F, 15) uint8, codes of lamps.STATES
    hue: np.ndarray     # (15,) calibrated hue of each lamp, degrees
    confidence: np.ndarray | None = None  # (F, 15) float in [0, 1]
    window: np.ndarray | None = None      # (F, 15) half-side px of each lamp's search window
    area: np.ndarray | None = None        # (F, 15) px of each lamp's matched blob; NaN unmeasured
    warnings: tuple[str, ...] = ()
    identified: np.ndarray | None = None  # (15,) int frame each lamp was identified in; -1 never


@dataclass(frozen=True)
class Capture:
    """The result of a capture, ready to be keyed onto an armature.

    joints are world coordinates in metres (Z up, subject faces -Y, +X is the subject's left) per
    front frame and lamp; rest_joints the base pose (paper 3.7). sync maps each front frame to the
    frame of each side take used for it.
    """

    name: str
    fps: float
    joints: np.ndarray          # (F, 15, 3)
    rest_joints: np.ndarray     # (15, 3)
    tracks: dict[str, Track]
    sync: dict[str, np.ndarray]  # "left"/"right" -> (F,) int
    report: dict = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    @property
    def frame_count(self) -> int:
        """Number of front frames (and so of keyed frames)."""
        return int(self.joints.shape[0])
