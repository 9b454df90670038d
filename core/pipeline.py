"""The whole capture chain, composed: three videos in, 3D joints per front frame out."""
from __future__ import annotations

import os
import re
import time

import cv2
import numpy as np

from .errors import TakeMismatchError, VideoError
from .files.cache import check_cache_dir, file_digest
from .files.staging import same_file
from .files.video import rate_origin, read_info, reading_warnings
from .lamps import LAMPS, MISSING, STATES, VIEWS
from .reconstruct.modes import joints_from_tracks, smoothing_warnings
from .settings import MODES, Settings
from .tracking.doubt import doubt_report
from .tracking.opening import FAR_SIDE_LAMPS, FAR_SIDE_SHARE, bend_evidence, far_side_share
from .tracking.second_pass import empty_readings, retrack_sides
from .tracking.views import Progress, track_views
from .values import Capture, Track, VideoInfo

#: A "front" word at the start or the end of a file's stem, with its separator.
_FRONT_WORD = re.compile(r"(?i)^front[ _.-]+|[ _.-]+front$")


def take_name(front_path: str) -> str:
    """A name for the capture: the front file's stem without a "front" word at its start or end.

    The word goes only with its separator (_ - . or space), in any case: walk_front.mp4 and
    front_walk.mp4 -> walk, Walk-Front-2.mp4 -> Walk-Front-2 (a "front" inside the name stays,
    as it does in storefront_dance or frontflip). A stem that is only "front" (front.mp4) takes
    its folder's name; the name is never empty ("lampcap" at worst).
    """
    stem = os.path.splitext(os.path.basename(front_path))[0]
    name = "" if stem.lower() == "front" else _FRONT_WORD.sub("", stem)
    if not name:
        name = os.path.basename(os.path.dirname(os.path.abspath(front_path)))
    return name or "lampcap"


def check_videos(infos: dict[str, VideoInfo]) -> None:
    """Raise VideoError for a take that is a still image (one frame an image reader can read)."""
    for view, info in infos.items():
        if info.frame_count == 1 and cv2.haveImageReader(info.path):
            raise VideoError(f"{info.path}: a still image, not a video; give the {view} take as "
                             "a video file")


def check_takes(infos: dict[str, VideoInfo]) -> None:
    """Raise TakeMismatchError unless the takes share frame rate and size (one camera)."""
    front = infos["front"]
    for view in ("left", "right"):
        other = infos[view]
        if abs(other.fps - front.fps) > 0.01 * front.fps:
            raise TakeMismatchError(
                f"{os.path.basename(other.path)} runs at {other.fps:g} frames/s"
                f"{rate_origin(other)} but {os.path.basename(front.path)} at {front.fps:g}"
                f"{rate_origin(front)}: film all three takes with the same camera settings")
        if (other.width, other.height) != (front.width, front.height):
            raise TakeMismatchError(
                f"{os.path.basename(other.path)} is {other.width}x{other.height} but "
                f"{os.path.basename(front.path)} is {front.width}x{front.height}: film all three "
                "takes with the same camera settings")


#: A side take whose knees and elbows bend, by this share of their bends, the way they would in
#: a mirrored take of its side is refused as mirrored (the sides' own takes: +0.31 or more).
MIRRORED_SHARE = -0.3
#: ... once its bends add up to this much (the sum of each frame's sine of the bend).
MIN_BEND = 5.0


def check_distinct(paths: dict[str, str]) -> None:
    """Raise TakeMismatchError if two views are given the same file (after resolving links) or
    files of the same content (a copy: the sizes, then the contents' digests, are equal)."""
    views = [view for view in VIEWS if paths.get(view)]
    for k, view in enumerate(views):
        for other in views[:k]:
            a, b = paths[other], paths[view]
            if same_file(a, b):
                why = "the same file"
            elif os.path.getsize(a) == os.path.getsize(b) and file_digest(a) == file_digest(b):
                why = "files of the same content (a copy?)"
            else:
                continue
            raise TakeMismatchError(f"the {other} take {os.path.basename(a)} and the {view} take "
                                    f"{os.path.basename(b)} are {why}: give each view the take "
                                    "filmed from it")


def check_side_takes(tracks: dict[str, Track], mirrored: bool = True) -> None:
    """Raise TakeMismatchError for a side take that is a front take (it shows the far side's
    lamps: opening.far_side_share) or, with `mirrored`, that is mirrored (its knees and elbows
    bend the wrong way for its side: opening.bend_evidence), naming the take. The simultaneous
    mode leaves the bends out: its cameras stand where they were put, where the image's bend
    misleads (the bench's circles3_1280 left take, unmirrored, read 42% mirrored); a mirrored
    side take is not caught there (its lamps still fit an epipolar geometry, 80% of them)."""
    for view in ("left", "right"):
        if view not in tracks:
            continue
        track, name = tracks[view], os.path.basename(tracks[view].info.path)
        share = far_side_share(track.state, view)
        if share >= FAR_SIDE_SHARE:
            far = "right" if view == "left" else "left"
            raise TakeMismatchError(
                f"{name} (given as the {view} take): it looks like a front take: "
                f"{share:.0%} of its frames show {FAR_SIDE_LAMPS} or more of the {far} side's "
                f"lamps, which a {view} take hides; give the take filmed from the performer's "
                f"{view} side")
        signed, total = bend_evidence(track.xy, track.state, view)
        if mirrored and total >= MIN_BEND and signed < MIRRORED_SHARE * total:
            raise TakeMismatchError(
                f"{name} (given as the {view} take): it looks mirrored: its knees and elbows "
                f"bend the wrong way for a {view} take ({-signed / total:.0%} of their bend); "
                "a front camera or phone may mirror its recording: un-mirror it (e.g. "
                f"ffmpeg -i {name} -vf hflip unmirrored.mp4)")


def capture(front: str, left: str | None, right: str | None, settings: Settings | None = None,
            progress: Progress | None = None, cache_dir: str | None = None) -> Capture:
    """Capture the motion filmed in three takes of the same performance.

    Parameters
    ----------
    front, left, right:
        Paths of the takes filmed from the front, the subject's left side and right side. In
        the front-only mode the side takes are not needed (pass None).
    settings:
        Capture settings; defaults to Settings().
    progress:
        Optional callback progress(view, frame, frame_count); return False to cancel
        (raises CancelledError). It is called from worker threads, one call at a time; where
        takes are tracked at once (track_views), calls for different views interleave.
    cache_dir:
        Optional folder of cached tracks (core.cache): a take tracked before with the same
        tracking settings is read from there instead of tracked again, so changing only the
        solve settings (mode, field of view, smoothing, base frame, height) re-solves at once.
        The report's "cache" says which takes hit. None: no cache.

    Returns
    -------
    Capture with joints in metres per front frame, the tracks, the sync maps and a report (its
    "doubtful": per view, the stretches where a lamp's identity is in doubt, tracking.doubt).

    Raises
    ------
    LampcapError (a subclass of it) with a message saying what to fix.
    """
    settings = Settings() if settings is None else settings
    if not isinstance(settings, Settings):
        named_mode = isinstance(settings, str) and settings in MODES
        hint = f" (Settings(mode={settings!r}))" if named_mode else ""
        raise TypeError(f"settings {settings!r}: give a lampcap Settings{hint}, not "
                        f"{type(settings).__name__}")
    if cache_dir is not None:
        check_cache_dir(cache_dir)
    started = time.perf_counter()
    paths = {"front": front, "left": left, "right": right}
    used = ("front",) if settings.mode == "front_only" else VIEWS
    if settings.mode == "simultaneous":   # filmed at once: front and one side camera or two
        used = tuple(v for v in VIEWS if paths[v]) if paths["front"] else VIEWS
        if len(used) < 2:
            raise TakeMismatchError("the simultaneous mode needs the front take and the left "
                                    "or right take (or both), filmed at the same time")
    for view in used:
        if not paths[view]:
            raise TakeMismatchError(f"no {view} take given: the {settings.mode} mode needs the "
                                    "front, left and right takes (or use the front_only mode)")
    infos = {view: read_info(paths[view]) for view in used}
    check_videos(infos)
    if len(used) == 3 and settings.mode != "simultaneous":   # one camera filmed all three
        check_takes(infos)
    check_distinct({view: paths[view] for view in used})
    readings = empty_readings(settings)
    tracks, thresholds, cache_hits = track_views(infos, settings, progress, cache_dir,
                                                 readings=readings)
    check_side_takes(tracks, mirrored=settings.mode != "simultaneous")
    tracks = retrack_sides(tracks, settings, progress, readings, cache_dir)
    joints, rest, maps, details = joints_from_tracks(tracks, settings)
    warnings = capture_warnings(tracks, details)
    doubt, doubtful = doubt_report(tracks, settings)
    warnings += doubt
    warnings += [w for view, track in tracks.items()
                 for w in reading_warnings(view, track.info, len(track.xy), settings.max_frames)]
    warnings += smoothing_warnings(settings, infos["front"].fps)
    seconds = time.perf_counter() - started
    report = _report(tracks, thresholds, maps, details, warnings, seconds)
    report["doubtful"] = doubtful
    if cache_dir is not None:
        report["cache"] = {view: "hit" if hit else "miss" for view, hit in cache_hits.items()}
    return Capture(name=take_name(front), fps=infos["front"].fps, joints=joints,
                   rest_joints=rest, tracks=tracks, sync=maps, report=report,
                   warnings=tuple(warnings))


def capture_warnings(tracks: dict[str, Track], details: dict) -> list[str]:
    """The warnings of a capture from its tracks and the 3D solve's details: each take's own,
    front lamps held unseen, side takes that match the front poorly, side cameras not placed."""
    warnings = [w for track in tracks.values() for w in track.warnings]
    front = tracks["front"]
    if details["front_lamp_frames_held"]:
        worst = [LAMPS[i] for i in np.argsort(-(front.state == MISSING).sum(0))[:3]
                 if (front.state[:, i] == MISSING).any()]
        warnings.append(f"front: {details['front_lamp_frames_held']} lamp-frames unseen were held "
                        f"at their last position (most: {', '.join(worst)})")
    for view in details["sync_disagreement"]:
        bad = float(np.mean(details["sync_disagreement"][view] > 0.05))
        if bad > 0.2:
            warnings.append(f"{view}: {bad:.0%} of front frames match the {view} take poorly; "
                            "is it the same motion?")
    for view, distance in details.get("camera_distance_m", {}).items():
        if view != "front" and not np.isfinite(distance):   # perspective.fit_view found none
            warnings.append(
                f"{os.path.basename(tracks[view].info.path)}: the {view} camera could not be "
                f"placed at the base frame (it needs the take's head and waist "
                f"there): its depth is not used, and the segments it would give fall back to "
                f"the front's foreshortening; choose a base frame (--base-frame) where the "
                f"{view} take shows them")
    return warnings


def identified_at(track: Track) -> dict[str, int | None]:
    """The frame each lamp of a take was identified in, by lamp name (None: never)."""
    if track.identified is None:
        return {}
    return {name: (int(f) if f >= 0 else None) for name, f in zip(LAMPS, track.identified)}


def _report(tracks, thresholds, maps, details, warnings, seconds) -> dict:
    views = {}
    for view, track in tracks.items():
        first = [LAMPS[i] for i in range(len(LAMPS)) if track.state[0, i] != MISSING]
        counts = {s: int((track.state == k).sum()) for k, s in enumerate(STATES)}
        views[view] = {"file": os.path.basename(track.info.path), "frames": int(track.xy.shape[0]),
                       "fps": track.info.fps, "width": track.info.width,
                       "height": track.info.height, "threshold": int(thresholds[view]),
                       "lamps_found_first_frame": first, "states": counts,
                       "identified_at": identified_at(track),
                       "lamp_hues": dict(zip(LAMPS, np.round(track.hue, 1).tolist()))}
    front = tracks["front"]
    report = {
        "frames": int(front.xy.shape[0]), "fps": front.info.fps,
        "views": views,
        "sync": {view: maps[view].tolist() for view in maps},
        "mode": details["mode"],
        "base_sizes_m": details["base_sizes_m"],
        "jitter_mm": details["jitter_mm"],
        "sync_disagreement": {v: np.round(a, 4).tolist()
                              for v, a in details["sync_disagreement"].items()},
        "warnings": warnings, "seconds": round(seconds, 3),
        "front_frames_per_second": round(front.xy.shape[0] / max(seconds, 1e-9), 2),
    }
    if "side_depth_share" in details:  # fused: how far each segment trusted the side takes
        report["side_depth_share"] = details["side_depth_share"]
        report["side_trust"] = details["side_trust"]
        report["side_azimuth_degrees"] = details["side_azimuth_degrees"]
    if "ambiguous_frames" in details:  # front-only: frames where a part's sign is a guess
        report["ambiguous_frames"] = details["ambiguous_frames"]
    if "cameras" in details:  # simultaneous: the cameras solved, each side's offset
        report["cameras"] = details["cameras"]
        report["sync_side_frames"] = {v: np.round(s, 3).tolist()
                                      for v, s in details["side_frames"].items()}
    if "ground_contact" in details:  # planted frames, foot slide before and after, shifts
        report["ground_contact"] = details["ground_contact"]
    return report
