"""Fix a lamp with Blender's own tracker: a capture's tracks as Movie Clips, and the re-solve.

*Send Tracks to Clips* gives each take of the active rig a Movie Clip (the take's video, named
``<rig>_<view>``) with one tracking track per lamp, named after the lamp: a marker on every
frame at the lamp's position (core.files.clip_markers), enabled where the take has the lamp
(measured, split, predicted, interpolated) and disabled where it is missing. The rig keeps the
clips' names (custom property ``lampcap_clips``); each clip keeps the track as it was sent
(``lampcap_sent``), so a marker the user did not touch keeps its state and confidence.

In the Movie Clip Editor the user fixes a bad stretch as with any track: moves markers, tracks
them with Blender's tracker, disables them where the lamp is hidden. *Solve from Clips* reads
the clips' tracks back (a marker moved, tracked or re-enabled is measured; a disabled one is
missing), solves them with the scene's settings (core.reconstruct.modes.joints_from_tracks)
and keys the result as the Capture operator does (a new action on the take's rig, all or
nothing). Nothing is tracked again. The class docstrings are the tooltips.
"""
from __future__ import annotations

import colorsys
import os
from dataclasses import asdict

import bpy
import numpy as np

from ..core.errors import LampcapError
from ..core.files import clip_markers
from ..core.files.staging import same_file
from ..core.lamps import LAMPS, STATES, VIEWS
from ..core.values import Capture, Track, VideoInfo
from . import capture_ops, inputs, properties, reference, rigs, rollback
from .operator_base import PollChecks, reports_errors

#: Custom property on a rig: view -> the name of the Movie Clip its tracks were sent to.
CLIPS_PROP = "lampcap_clips"
#: Custom property on a clip: the track as it was sent (view, video, positions, states...).
SENT_PROP = "lampcap_sent"


def _clip_for(rig, view: str, path: str):
    """The rig's clip of this view if it still shows the take, else a new clip of the take."""
    name = rig.get(CLIPS_PROP, {}).get(view)
    clip = bpy.data.movieclips.get(name) if name else None
    if clip is not None and clip.library is None and same_file(
            bpy.path.abspath(clip.filepath), path):
        return clip
    try:
        clip = bpy.data.movieclips.load(path, check_existing=False)
    except RuntimeError as e:
        raise LampcapError(f"{path}: Blender cannot load the {view} take as a movie clip "
                           f"({e})") from e
    clip.name = f"{rig.name}_{view}"
    return clip


def write_track(clip, track: Track, frame_start: int = 1) -> None:
    """Put a take's track on a clip: one tracking track per lamp (made if the clip has none of
    that name), a marker on each of the take's frames (marker frame k + 1 is take frame k),
    disabled where the lamp is missing; markers past the take are removed. The clip starts at
    scene frame `frame_start`, as the capture's keys do, and remembers the track (SENT_PROP).

    Raises LampcapError if Blender shows the video at another size than lampcap read it.
    """
    info = track.info
    size = tuple(clip.size)
    if size != (info.width, info.height):
        raise LampcapError(f"{clip.name}: Blender shows {os.path.basename(info.path)} at "
                           f"{size[0]}x{size[1]}, LampCap tracked it at {info.width}x"
                           f"{info.height} (a rotated video?); its tracks cannot be sent")
    co, enabled = clip_markers.to_markers(track.xy, track.state, info.width, info.height)
    frames = len(co)
    clip.frame_start, clip.frame_offset = frame_start, 0
    for i, lamp in enumerate(LAMPS):
        found = clip.tracking.tracks.get(lamp)
        found = found or clip.tracking.tracks.new(name=lamp, frame=1)
        for k in range(frames):
            marker = found.markers.insert_frame(k + 1, co=tuple(co[k, i]))
            marker.mute = not enabled[k, i]
        for frame in [m.frame for m in found.markers if not 1 <= m.frame <= frames]:
            found.markers.delete_frame(frame)
        if np.isfinite(track.hue[i]):
            found.color = colorsys.hsv_to_rgb(float(track.hue[i]) / 360.0 % 1.0, 0.8, 1.0)
            found.use_custom_color = True
    clip[SENT_PROP] = _sent(track)


def _sent(track: Track) -> dict:
    """What a clip remembers of the track sent to it (ID properties: plain lists)."""
    def flat(values, fill):
        return (np.full(track.state.shape, fill) if values is None
                else np.asarray(values, float)).ravel().tolist()

    return {"view": track.view, "info": asdict(track.info), "frames": int(len(track.xy)),
            "xy": np.asarray(track.xy, float).ravel().tolist(),
            "state": np.asarray(track.state, int).ravel().tolist(),
            "confidence": flat(track.confidence, 1.0), "area": flat(track.area, np.nan),
            "hue": np.asarray(track.hue, float).tolist(),
            "identified": ([] if track.identified is None
                           else np.asarray(track.identified, int).tolist())}


def send_tracks(context: bpy.types.Context, rig, tracks: dict[str, Track]) -> dict[str, str]:
    """Send each take's track to its clip (write_track), all or nothing: the rig's clips are
    reused where they show the take, new ones are loaded for the others. The rig remembers the
    clips (CLIPS_PROP); returns view -> clip name."""
    before = rollback.datablocks(("movieclips",))
    try:
        names = {}
        for view in [v for v in VIEWS if v in tracks]:
            clip = _clip_for(rig, view, os.path.abspath(tracks[view].info.path))
            write_track(clip, tracks[view], context.scene.frame_start)
            names[view] = clip.name
    except BaseException:
        rollback.remove_added(before)
        raise
    rig[CLIPS_PROP] = names
    return names


def read_track(clip) -> tuple[Track, int]:
    """The track a clip holds now, and how many lamp-frames the user changed
    (clip_markers.edited_states): positions from its lamps' markers, states kept where a
    marker is as it was sent; a changed marker is sure (confidence 1) where enabled.

    Raises LampcapError if LampCap did not send the clip, or a lamp's track is gone.
    """
    sent = clip.get(SENT_PROP)
    if sent is None:
        raise LampcapError(f"{clip.name}: LampCap sent no tracks to this clip; use Send Tracks "
                           "to Clips on the rig")
    info = sent["info"].to_dict()
    info = VideoInfo(**{**info, "variable_rate": bool(info.get("variable_rate", False))})
    frames, lamps = int(sent["frames"]), len(LAMPS)

    def array(key, dtype=float):
        return np.asarray(sent[key].to_list() if len(sent[key]) else [], dtype)

    co = np.zeros((frames, lamps, 2))
    enabled = np.zeros((frames, lamps), bool)
    for i, lamp in enumerate(LAMPS):
        found = clip.tracking.tracks.get(lamp)
        if found is None:
            raise LampcapError(f"{clip.name}: the track {lamp} is gone; every lamp needs its "
                               "track (disable its markers where the lamp is hidden)")
        count = len(found.markers)
        at, pos, mute = (np.zeros(count, np.int32), np.zeros(2 * count, np.float32),
                         np.zeros(count, bool))
        found.markers.foreach_get("frame", at)
        found.markers.foreach_get("co", pos)
        found.markers.foreach_get("mute", mute)
        inside = (at >= 1) & (at <= frames)
        co[at[inside] - 1, i] = pos.reshape(-1, 2)[inside]
        enabled[at[inside] - 1, i] = ~mute[inside]
    xy = clip_markers.from_markers(co, enabled, info.width, info.height)
    shape = (frames, lamps)
    state, changed = clip_markers.edited_states(array("xy").reshape(shape + (2,)),
                                                array("state", np.uint8).reshape(shape),
                                                xy, enabled)
    confidence = np.where(changed, enabled.astype(float), array("confidence").reshape(shape))
    area = np.where(changed, np.nan, array("area").reshape(shape))
    identified = array("identified", int)
    track = Track(view=str(sent["view"]), info=info, xy=xy, state=state, hue=array("hue"),
                  confidence=confidence, area=area,
                  identified=identified if identified.size == lamps else None)
    return track, int(changed.sum())


def clips_of(rig, views) -> dict:
    """The rig's clips of these views, by view. LampcapError, naming the first, if the rig
    has none sent or a clip is no longer in the file."""
    names = rig.get(CLIPS_PROP)
    if not names:
        raise LampcapError(f"{rig.name}: no tracks were sent to clips from this rig; use Send "
                           "Tracks to Clips first")
    clips = {}
    for view in views:
        name = names.get(view)
        clip = bpy.data.movieclips.get(name) if name else None
        if not name:
            raise LampcapError(f"{rig.name}: no {view} take was sent to a clip; capture the "
                               "take in a mode that uses it and send its tracks again")
        if clip is None:
            raise LampcapError(f"{rig.name}: the {view} take's clip {name} is not in this "
                               "file; send the tracks to clips again (Send Tracks to Clips)")
        clips[view] = clip
    return clips


def solve_from_clips(rig, settings) -> tuple[Capture, dict[str, int]]:
    """A Capture solved from the rig's clips as they are now, and how many lamp-frames were
    edited in each; the scene is not touched. LampcapError if a clip or a track is missing."""
    from ..core.reconstruct.modes import joints_from_tracks, smoothing_warnings
    from ..core.tracking.doubt import doubt_report

    views = ("front",) if settings.mode == "front_only" else VIEWS
    read = {view: read_track(clip) for view, clip in clips_of(rig, views).items()}
    tracks = {view: track for view, (track, _) in read.items()}
    edited = {view: count for view, (_, count) in read.items()}
    joints, rest, maps, details = joints_from_tracks(tracks, settings)
    front = tracks["front"].info
    doubt, doubtful = doubt_report(tracks, settings)   # what the user's edits left in doubt
    warnings = smoothing_warnings(settings, front.fps) + doubt
    report = {"frames": int(len(joints)), "fps": front.fps, "mode": details["mode"],
              "solved_from_clips": {view: clip for view, clip in rig[CLIPS_PROP].items()
                                    if view in tracks},
              "edited_lamp_frames": edited,
              "views": {view: {"file": os.path.basename(t.info.path),
                               "states": {s: int((t.state == k).sum())
                                          for k, s in enumerate(STATES)}}
                        for view, t in tracks.items()},
              "sync": {view: maps[view].tolist() for view in maps},
              "base_sizes_m": details["base_sizes_m"], "jitter_mm": details["jitter_mm"],
              "doubtful": doubtful,
              "warnings": warnings}
    for key in ("ambiguous_frames", "ground_contact"):
        if key in details:
            report[key] = details[key]
    name = rig.get(rigs.TAKE_PROP) or capture_ops.pipeline().take_name(front.path)
    return Capture(name=name, fps=front.fps, joints=joints, rest_joints=rest, tracks=tracks,
                   sync=maps, report=report, warnings=tuple(warnings)), edited


class _RigOperator(PollChecks):
    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if not cls.has_settings(context) or not cls.in_object_mode(context, "use clips"):
            return False
        if not rigs.is_lampcap_armature(obj) or not reference.has_fit(obj):
            cls.poll_message_set("Make a captured LampCap rig active")
            return False
        return True


class LAMPCAP_OT_send_tracks_to_clips(_RigOperator, bpy.types.Operator):
    """Send the rig's lamp tracks to Movie Clips, a track per lamp, to fix with Blender's tracker"""

    bl_idname = "lampcap.send_tracks_to_clips"
    bl_label = "Send Tracks to Clips"
    bl_options = {'REGISTER', 'UNDO'}

    @reports_errors
    def execute(self, context):
        rig = context.active_object
        paths, settings = capture_ops.capture_inputs(context)
        if not same_file(paths[0], rig[reference.FRONT_PROP]):
            raise LampcapError(f"{rig.name} was captured from {rig[reference.FRONT_PROP]}, "
                               f"but the panel's front take is {paths[0]}: pick the rig's takes "
                               "in the panel")
        capture = capture_ops.pipeline().capture(
            *paths, settings, progress=None, cache_dir=capture_ops.cache_folder(self, context))
        names = send_tracks(context, rig, capture.tracks)
        self.report({'INFO'}, f"{rig.name}: {len(LAMPS)} lamp tracks sent to "
                              f"{', '.join(names.values())}; fix them in the Movie Clip Editor, "
                              "then Solve from Clips")
        return {'FINISHED'}


class LAMPCAP_OT_solve_from_clips(_RigOperator, bpy.types.Operator):
    """Solve the rig again from its Movie Clips' lamp tracks, as edited there, into a new action"""

    bl_idname = "lampcap.solve_from_clips"
    bl_label = "Solve from Clips"
    bl_options = {'REGISTER', 'UNDO'}

    new_rig = False  #: what the Capture operator's finish() reads: key onto the take's rig
    finish = capture_ops.LAMPCAP_OT_capture.finish

    @reports_errors
    def execute(self, context):
        rig = context.active_object
        names = rig[CLIPS_PROP].to_dict() if CLIPS_PROP in rig else None
        settings = capture_ops.capture_settings(context)
        capture, edited = solve_from_clips(rig, settings)
        result = self.finish(context, capture, settings)
        keyed = context.view_layer.objects.active
        if names and keyed is not None and keyed != rig:
            keyed[CLIPS_PROP] = names  # a new rig (the rest pose moved) keeps the clips
        self.report({'INFO'}, "solved from " + ", ".join(
            f"{names[v]} ({n} lamp-frames edited)" for v, n in edited.items()))
        return result


classes = (LAMPCAP_OT_send_tracks_to_clips, LAMPCAP_OT_solve_from_clips)
