"""core/cache.py: per-take tracks cached by content and tracking settings; real takes."""
from __future__ import annotations

import os
import shutil

import numpy as np
import pytest

from lampcap.core.files import cache
from lampcap.core.errors import CancelledError, LampcapError
from lampcap.core.pipeline import capture
from lampcap.core.settings import Settings


def _files(folder):
    return sorted(os.listdir(folder))


def test_a_second_capture_reads_every_take_from_the_cache_and_gives_the_same_joints(
        bad_inputs, tmp_path):
    takes = bad_inputs["good"]
    plain = capture(*takes)
    first = capture(*takes, cache_dir=str(tmp_path))
    assert first.report["cache"] == {"front": "miss", "left": "miss", "right": "miss"}
    # One track per take, and one per side take tracked again with the front's heights.
    assert len(_files(tmp_path)) == 5 and all(f.endswith(".npz") for f in _files(tmp_path))
    second = capture(*takes, cache_dir=str(tmp_path))
    assert len(_files(tmp_path)) == 5
    assert second.report["cache"] == {"front": "hit", "left": "hit", "right": "hit"}
    np.testing.assert_array_equal(second.joints, plain.joints)
    for view in ("front", "left", "right"):
        a, b = plain.tracks[view], second.tracks[view]
        np.testing.assert_array_equal(a.xy, b.xy)
        np.testing.assert_array_equal(a.state, b.state)
        np.testing.assert_array_equal(a.hue, b.hue)
        np.testing.assert_array_equal(a.confidence, b.confidence)
        np.testing.assert_array_equal(a.window, b.window)
        np.testing.assert_array_equal(a.area, b.area)
        assert a.warnings == b.warnings and b.info.path == takes[("front", "left",
                                                                  "right").index(view)]
    assert second.report["views"] == plain.report["views"]


@pytest.mark.parametrize("change, hit", [
    ({"mode": "paper"}, True), ({"smoothing_hz": 2.0}, True), ({"fov_deg": 55.0}, True),
    ({"subject_height": 1.9}, True), ({"min_lamp_area": 12.0}, False),
    ({"search_window": 14.0}, False), ({"palette": {**Settings().palette, "head": 10.0}}, False),
])
def test_only_settings_that_change_tracking_miss(bad_inputs, tmp_path, change, hit):
    takes = bad_inputs["good"]
    capture(*takes, cache_dir=str(tmp_path))
    again = capture(*takes, Settings(**change), cache_dir=str(tmp_path))
    assert set(again.report["cache"].values()) == {"hit" if hit else "miss"}
    if hit:
        np.testing.assert_array_equal(again.joints, capture(*takes, Settings(**change)).joints)


def test_the_key_is_the_content_not_the_path(bad_inputs, tmp_path):
    takes = [str(tmp_path / f"{v}.mp4") for v in ("front", "left", "right")]
    for src, dst in zip(bad_inputs["good"], takes):
        shutil.copy(src, dst)
    folder = str(tmp_path / "cache")
    capture(*bad_inputs["good"], cache_dir=folder)
    moved = capture(*takes, cache_dir=folder)
    assert set(moved.report["cache"].values()) == {"hit"}
    assert moved.tracks["front"].info.path == takes[0]
    with open(takes[1], "ab") as handle:  # the left take edited: only it misses
        handle.write(b"\0")
    edited = capture(*takes, cache_dir=folder)
    assert edited.report["cache"] == {"front": "hit", "left": "miss", "right": "hit"}


@pytest.mark.parametrize("damage", ["garbage", "truncated", "empty", "wrong_key"])
def test_a_damaged_cache_file_is_ignored_and_rebuilt(bad_inputs, tmp_path, damage):
    takes = bad_inputs["good"]
    plain = capture(*takes, cache_dir=str(tmp_path))
    front = next(f for f in _files(tmp_path) if ".front." in f)
    path = tmp_path / front
    data = path.read_bytes()
    if damage == "garbage":
        path.write_bytes(b"not an npz" * 100)
    elif damage == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "empty":
        path.write_bytes(b"")
    else:
        key = cache.track_key(takes[0], "front", Settings())
        track, threshold = cache.load_track(str(path), key, plain.tracks["front"].info)
        cache.save_track(str(path), "0" * 32, track, threshold)
    again = capture(*takes, cache_dir=str(tmp_path))
    assert again.report["cache"] == {"front": "miss", "left": "hit", "right": "hit"}
    np.testing.assert_array_equal(again.joints, plain.joints)
    assert capture(*takes, cache_dir=str(tmp_path)).report["cache"]["front"] == "hit"
    assert not [f for f in _files(tmp_path) if f.endswith(".part")]


def test_a_file_cached_before_areas_were_kept_still_loads_without_them(bad_inputs, tmp_path):
    plain = capture(*bad_inputs["good"], cache_dir=str(tmp_path))
    front = plain.tracks["front"]
    assert front.area.shape == front.state.shape
    measured = np.isin(front.state, (0, 1))   # measured, split
    assert np.isfinite(front.area[measured]).all() and np.isnan(front.area[~measured]).all()
    path = tmp_path / next(f for f in _files(tmp_path) if ".front." in f)
    with np.load(path) as data:
        old = {k: data[k] for k in data.files if k != "area"}
    np.savez(path, **old)
    key = str(old["key"])
    track, _ = cache.load_track(str(path), key, front.info)
    assert track.area is None
    np.testing.assert_array_equal(track.xy, front.xy)


def test_a_cache_hit_still_reports_progress_and_can_be_cancelled(bad_inputs, tmp_path):
    takes = bad_inputs["good"]
    capture(*takes, cache_dir=str(tmp_path))
    calls = []
    capture(*takes, cache_dir=str(tmp_path), progress=lambda *a: calls.append(a))
    assert sorted(calls) == [("front", 9, 10), ("left", 9, 10), ("right", 9, 10)]
    with pytest.raises(CancelledError, match="nothing was changed"):
        capture(*takes, cache_dir=str(tmp_path), progress=lambda view, *a: view != "left")


def test_a_cache_that_cannot_be_saved_costs_speed_not_the_capture(bad_inputs, tmp_path,
                                                                   monkeypatch):
    """A full or read-only cache folder: the capture runs, every take a miss."""
    def full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(cache, "save_track", full)
    result = capture(*bad_inputs["good"], cache_dir=str(tmp_path / "cache"))
    assert set(result.report["cache"].values()) == {"miss"} and result.frame_count == 10


def test_a_file_where_the_cache_folder_goes_is_refused(bad_inputs, tmp_path):
    """Before (issue 14, item 10): the cache was silently not used."""
    blocker = tmp_path / "file"
    blocker.write_text("a file where the cache folder should be")
    with pytest.raises(LampcapError, match=r"cache_dir \S+/file/cache: a file, not a folder"):
        capture(*bad_inputs["good"], cache_dir=str(blocker / "cache"))


def test_re_solving_the_sample_from_the_cache_decodes_no_frame(sample_takes, tmp_path,
                                                               monkeypatch):
    """A re-solve with new settings reads the tracks from the cache: no take's frames are
    decoded (its speed is tools/bench.py's to measure, not a test's)."""
    from lampcap.core.files import stream
    from lampcap.core.tracking import opening

    capture(*sample_takes, cache_dir=str(tmp_path))

    def no_decoding(path, *args, **kwargs):
        raise AssertionError(f"{path} decoded again")

    for reader in (stream, opening):
        monkeypatch.setattr(reader, "iter_frames", no_decoding)
    again = capture(*sample_takes, Settings(smoothing_hz=3.0, fov_deg=45.0),
                    cache_dir=str(tmp_path))
    assert set(again.report["cache"].values()) == {"hit"}
