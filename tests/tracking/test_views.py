"""Takes tracked at once share the machine's cores."""
from lampcap.core.tracking import views


def test_each_take_decodes_on_its_share_of_the_cores(monkeypatch):
    for cores, takes, threads in ((2, 1, 2), (1, 1, 1), (4, 2, 2), (8, 1, 8), (8, 3, 2),
                                  (2, 3, 1)):
        monkeypatch.setattr(views, "_cores", lambda cores=cores: cores)
        assert views.decoder_threads(takes) == threads


def test_a_take_tracked_again_from_its_reading_is_tracked_as_from_its_video(sample_takes):
    import numpy as np

    from lampcap.core.files.video import read_info
    from lampcap.core.settings import Settings

    info, settings = read_info(sample_takes[1]), Settings()
    reading = views.Reading()
    first, _ = views.track_take(info, "left", settings, reading=reading)
    assert reading.complete
    assert len(reading.opening.detections) + len(reading.later) == len(first.xy)
    # Replayed (nothing decoded: the path is gone) and decoded again: the same tracks.
    gone = views.VideoInfo(**{**info.__dict__, "path": "/nonexistent/left.mp4"})
    again, _ = views.track_take(gone, "left", settings, reading=reading)
    decoded, _ = views.track_take(info, "left", settings)
    for track in (again, decoded):
        assert np.array_equal(track.xy, first.xy, equal_nan=True)
        assert np.array_equal(track.state, first.state)
