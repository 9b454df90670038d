"""A cache of per-take tracks, so changing only how 3D is solved re-solves in well under a second.

Tracking a take (detection, identification, tracking: ``tracking.views.track_take``) is most of a
capture's time, and it depends only on the video and on the settings that detection and tracking
read. The solve settings (:data:`SOLVE_ONLY`: mode, field of view, smoothing, base frame, height)
do not change a track, so a cached track serves every solve of the same take.

A cache entry is one ``.npz`` file (``np.savez``, no pickles) named after the take, its view and a
key that hashes:

- the video file's whole content (BLAKE2b) and its size: a renamed or copied take still hits, an
  edited one misses;
- every Settings field except :data:`SOLVE_ONLY` (so a field added later invalidates by default);
- the view (front, left, right),
- the source of the core modules that track (a changed tracker never serves old tracks), and
- for a side take tracked again with the front's heights (tracking.second_pass), the digest of
  those heights: a capture caches five tracks, its three takes' and the side takes' second.

The cache folder is safe to delete at any time. A file that cannot be read, whose content does
not match its key, or that is not a track lampcap wrote for the take (every array's dtype, shape
and values checked, its expanded size capped before anything is expanded: load_track) is ignored
and rebuilt. Never imports bpy.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import tempfile
import zipfile

import numpy as np

from ..lamps import LAMPS, STATES, VIEWS
from ..settings import Settings
from .staging import nearest_existing
from ..values import Track, VideoInfo

#: Settings fields that only the 3D solve reads: they are not part of a track's key.
SOLVE_ONLY = frozenset({"mode", "fov_deg", "smoothing_hz", "base_frame", "subject_height"})

#: Bumped when the file layout changes.
FORMAT = 1

#: Core modules and packages (paths under core/) whose source decides a track: their bytes
#: are part of every key.
_TRACKING_MODULES = ("detection", "tracking", "files/video.py", "files/stream.py", "lamps.py",
                     "settings.py", "values.py")
_CHUNK = 1 << 20
_code_key: str | None = None


def file_digest(path: str) -> str:
    """BLAKE2b of the file's whole content and its size, as hex (about 1 GB/s)."""
    digest = hashlib.blake2b(digest_size=20)
    size = 0
    with open(path, "rb") as handle:
        while chunk := handle.read(_CHUNK):
            digest.update(chunk)
            size += len(chunk)
    digest.update(size.to_bytes(8, "little"))
    return digest.hexdigest()


def _tracking_code_key() -> str:
    global _code_key
    if _code_key is None:
        digest = hashlib.blake2b(digest_size=16)
        core = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        for name in _TRACKING_MODULES:
            path = os.path.join(core, name)
            files = sorted(os.path.join(name, f) for f in os.listdir(path) if f.endswith(".py")) \
                if os.path.isdir(path) else [name]
            for file in files:
                with open(os.path.join(core, file), "rb") as handle:
                    digest.update(file.encode() + b"\0" + handle.read())
        _code_key = digest.hexdigest()
    return _code_key


def tracking_settings(settings: Settings) -> dict:
    """The settings that decide a track (every field but :data:`SOLVE_ONLY`), JSON-ready."""
    values = {}
    for f in dataclasses.fields(settings):
        if f.name in SOLVE_ONLY:
            continue
        value = getattr(settings, f.name)
        if isinstance(value, dict):
            value = {k: float(v) for k, v in sorted(value.items())}
        values[f.name] = value
    return values


def track_key(path: str, view: str, settings: Settings, given: str = "") -> str:
    """The cache key of a take's track: content, view, tracking settings and tracking code, and
    `given`: a digest of anything else the track was computed from (a side take's second pass:
    the front's heights; empty for a take tracked on its own)."""
    fields = {"format": FORMAT, "file": file_digest(path), "view": view,
              "settings": tracking_settings(settings), "code": _tracking_code_key()}
    if given:
        fields["given"] = given
    text = json.dumps(fields, sort_keys=True, default=repr)
    return hashlib.blake2b(text.encode(), digest_size=16).hexdigest()


def entry_path(cache_dir: str, path: str, view: str, key: str) -> str:
    """Where a take's cached track lives: ``<cache_dir>/<stem>.<view>.<key>.npz``."""
    stem = os.path.splitext(os.path.basename(path))[0]
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in stem)[:60] or "take"
    return os.path.join(cache_dir, f"{safe}.{view}.{key}.npz")


#: Track arrays that tracks cached by older versions may lack (None when absent).
_OPTIONAL_ARRAYS = ("confidence", "window", "area", "identified")


def save_track(file: str, key: str, track: Track, threshold: int) -> None:
    """Write a track (and its take's threshold) atomically: a crash never leaves half a file."""
    folder = os.path.dirname(os.path.abspath(file))
    os.makedirs(folder, exist_ok=True)
    arrays = {"key": np.array(key), "view": np.array(track.view),
              "threshold": np.array(int(threshold)), "xy": track.xy, "state": track.state,
              "hue": track.hue, "warnings": np.array(list(track.warnings), dtype=str)}
    for name in _OPTIONAL_ARRAYS:
        value = getattr(track, name)
        if value is not None:
            arrays[name] = value
    handle, temporary = tempfile.mkstemp(dir=folder, suffix=".part")
    try:
        with os.fdopen(handle, "wb") as out:
            np.savez(out, **arrays)
        os.replace(temporary, file)
    except BaseException:
        if os.path.exists(temporary):
            os.remove(temporary)
        raise


#: A cached track holds about 615 bytes a frame (xy, state, confidence, window, area); an entry
#: may expand to ENTRY_BYTES_PER_FRAME a frame of its take, plus ENTRY_BYTES_BESIDES, no more.
ENTRY_BYTES_PER_FRAME = 2048
ENTRY_BYTES_BESIDES = 1 << 20
#: A take's track carries a few warnings; an entry with more is not one lampcap wrote.
_MOST_WARNINGS = 100


def most_frames(info: VideoInfo, max_frames: int | None = None) -> int:
    """The most frames a track of the take may have: the frames its file announces (with a
    little slack: some containers estimate their count), or max_frames if fewer."""
    most = info.frame_count + info.frame_count // 100 + 2
    return most if max_frames is None else min(most, max_frames)


def load_track(file: str, key: str, info: VideoInfo,
               max_frames: int | None = None) -> tuple[Track, int] | None:
    """The cached track in `file` for `info`'s take, or None if absent, unreadable, stale or not
    a track lampcap wrote for that take (the caller then tracks the take again).

    The file is checked before anything of it is used: the sizes its members expand to (from
    the zip directory, before any is expanded: at most ENTRY_BYTES_PER_FRAME a frame of the
    take), every array's dtype and shape, the frame count (at least one, at most
    most_frames(info, max_frames)) and every value's range (see _checked). The cache folder may
    come with a shared project folder: an entry is data, never trusted.
    The returned track carries `info` (the take's current path), not the path it was cached from.
    """
    limit = ENTRY_BYTES_BESIDES + ENTRY_BYTES_PER_FRAME * most_frames(info, max_frames)
    try:
        arrays = _read_entry(file, limit)
    except Exception:  # absent, truncated, not an npz, a zipfile.BadZipFile: ignored, rebuilt
        return None
    if arrays is None or not _is_text(arrays.get("key"), 0) or str(arrays["key"]) != key:
        return None
    return _checked(arrays, info, max_frames)


#: Readers of the .npy headers np.savez writes, by format version.
_HEADERS = {(1, 0): np.lib.format.read_array_header_1_0,
            (2, 0): np.lib.format.read_array_header_2_0}


def _read_entry(file: str, limit: int) -> dict[str, np.ndarray] | None:
    """The arrays of an .npz file by name; None where they would expand past `limit` bytes in
    all, or one holds Python objects. Each member's size is read from the zip directory and its
    array's header before its data is expanded."""
    arrays = {}
    with zipfile.ZipFile(file) as archive:
        members = archive.infolist()
        if sum(member.file_size for member in members) > limit:
            return None
        for member in members:
            if not member.filename.endswith(".npy"):
                return None
            with archive.open(member) as handle:
                version = np.lib.format.read_magic(handle)
                if version not in _HEADERS:
                    return None
                shape, fortran, dtype = _HEADERS[version](handle)
                count = int(np.prod(shape, dtype=object))
                size = count * dtype.itemsize
                if dtype.hasobject or max(count, size) > member.file_size:
                    return None
                data = handle.read(size)
                if len(data) != size:
                    return None
                arrays[member.filename[:-4]] = np.frombuffer(data, dtype).reshape(
                    shape, order="F" if fortran else "C").copy()
    return arrays


def _is_text(value, ndim: int) -> bool:
    return isinstance(value, np.ndarray) and value.dtype.kind == "U" and value.ndim == ndim


def _floats(value, shape: tuple, low: float, high: float, nan: bool) -> np.ndarray | None:
    """value as float64 if it is a real float array of `shape` with every value in [low, high]
    (NaN too where `nan`), else None."""
    if not isinstance(value, np.ndarray) or value.dtype.kind != "f" or value.shape != shape:
        return None
    value = value.astype(np.float64)
    known = value[~np.isnan(value)] if nan else value
    if not np.isfinite(known).all() or (known.size and (known.min() < low or known.max() > high)):
        return None
    return value


def _integers(value, shape: tuple, low: int, high: int, dtype) -> np.ndarray | None:
    """value as `dtype` if it is an integer array of `shape` with every value in [low, high],
    else None."""
    if not isinstance(value, np.ndarray) or value.dtype.kind not in "iu" or value.shape != shape:
        return None
    if value.size and (value.min() < low or value.max() > high):
        return None
    return value.astype(dtype)


def _checked(arrays: dict, info: VideoInfo, max_frames: int | None) -> tuple[Track, int] | None:
    """The track and threshold in an entry's arrays, if each is what save_track writes for this
    take: else None.

    xy: float (F, 15, 2), NaN or within ten frame sizes of the frame; state: integer codes of
    lamps.STATES; hue: 15 finite degrees in [0, 360]; confidence in [0, 1]; window and area:
    NaN or not negative; identified: frames in [-1, F); threshold: 0 to 255; view: one of
    lamps.VIEWS; warnings: text. F is from 1 to most_frames(info, max_frames).
    """
    xy = arrays.get("xy")
    if not isinstance(xy, np.ndarray) or xy.ndim != 3:
        return None
    frames, lamps = xy.shape[0], len(LAMPS)
    if not 1 <= frames <= most_frames(info, max_frames):
        return None
    span = 11.0 * max(info.width, info.height)
    rows = (frames, lamps)
    checked = {"xy": _floats(xy, (frames, lamps, 2), -span, span, nan=True),
               "state": _integers(arrays.get("state"), rows, 0, len(STATES) - 1, np.uint8),
               "hue": _floats(arrays.get("hue"), (lamps,), 0.0, 360.0, nan=False)}
    optional = {"confidence": lambda v: _floats(v, rows, 0.0, 1.0, nan=False),
                "window": lambda v: _floats(v, rows, 0.0, np.inf, nan=True),
                "area": lambda v: _floats(v, rows, 0.0, np.inf, nan=True),
                "identified": lambda v: _integers(v, (lamps,), -1, frames - 1, np.int64)}
    for name in _OPTIONAL_ARRAYS:  # tracks cached by older versions may lack one: None
        checked[name] = optional[name](arrays[name]) if name in arrays else None
        if name in arrays and checked[name] is None:
            return None
    threshold = _integers(arrays.get("threshold"), (), 0, 255, np.int64)
    view, warnings = arrays.get("view"), arrays.get("warnings")
    if (any(checked[name] is None for name in ("xy", "state", "hue")) or threshold is None
            or not _is_text(view, 0) or str(view) not in VIEWS or not _is_text(warnings, 1)
            or len(warnings) > _MOST_WARNINGS):
        return None
    track = Track(view=str(view), info=info, warnings=tuple(str(w) for w in warnings), **checked)
    return track, int(threshold)


def default_cache_dir() -> str:
    """A per-user cache folder: $LAMPCAP_CACHE_DIR if set, else $XDG_CACHE_HOME/lampcap, else
    ~/.cache/lampcap (or the platform's temp folder when there is no home)."""
    if os.environ.get("LAMPCAP_CACHE_DIR"):
        return os.environ["LAMPCAP_CACHE_DIR"]
    base = os.environ.get("XDG_CACHE_HOME") or (
        os.path.join(os.path.expanduser("~"), ".cache") if os.path.expanduser("~") != "~"
        else tempfile.gettempdir())
    return os.path.join(base, "lampcap")


def check_cache_dir(cache_dir) -> None:
    """Raise TypeError unless `cache_dir` is a path, LampcapError if a file stands where it is or
    on the way to it (a missing folder is made when the first track is saved)."""
    from ..errors import LampcapError

    if not isinstance(cache_dir, (str, os.PathLike)):
        raise TypeError(f"cache_dir {cache_dir!r}: give the path of a folder, or None for no "
                        "cache")
    found = nearest_existing(cache_dir)
    if not os.path.isdir(found):
        where = "" if found == os.path.abspath(cache_dir) else f" ({found} is one)"
        raise LampcapError(f"cache_dir {cache_dir}: a file, not a folder{where}; give a folder "
                           "(made if missing), or None for no cache")


def has_track(info: VideoInfo, view: str, settings: Settings, cache_dir: str) -> bool:
    """Whether the cache holds a usable track of this take for these settings."""
    key = track_key(info.path, view, settings)
    file = entry_path(cache_dir, info.path, view, key)
    return os.path.isfile(file) and load_track(file, key, info, settings.max_frames) is not None


def cached_track(info: VideoInfo, view: str, settings: Settings, cache_dir: str, compute,
                 progress=None, given: str = "") -> tuple[Track, int, bool]:
    """The take's track from the cache, else ``compute()`` (then cached).

    compute is called with no arguments and returns (Track, threshold), like
    ``tracking.views.track_take``. Returns (track, threshold, hit). A hit still calls
    ``progress(view, last, total)`` once, so a progress bar moves and a cancel is honoured: it
    returns False to cancel, and then :class:`CancelledError` is raised. given: see track_key.
    """
    from ..errors import CancelledError

    key = track_key(info.path, view, settings, given)
    file = entry_path(cache_dir, info.path, view, key)
    found = load_track(file, key, info, settings.max_frames) if os.path.isfile(file) else None
    if found is not None:
        track, threshold = found
        total = track.xy.shape[0]
        if progress is not None and progress(view, total - 1, total) is False:
            raise CancelledError("capture cancelled; nothing was changed")
        return track, threshold, True
    track, threshold = compute()
    try:
        save_track(file, key, track, threshold)
    except OSError:
        pass  # a read-only or full cache folder costs speed, never a capture
    return track, threshold, False
