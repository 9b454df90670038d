"""Takes tracked at once share the machine's cores; tracking goes on after the opening."""
import dataclasses

import numpy as np

from lampcap.core.files.video import read_info
from lampcap.core.settings import Settings
from lampcap.core.tracking import views
from lampcap.core.tracking.opening import read_opening
from tests.small_takes import write_take


def test_each_take_decodes_on_its_share_of_the_cores(monkeypatch):
    for cores, takes, threads in ((2, 1, 2), (1, 1, 1), (4, 2, 2), (8, 1, 8), (8, 3, 2),
                                  (2, 3, 1)):
        monkeypatch.setattr(views, "_cores", lambda cores=cores: cores)
        assert views.decoder_threads(takes) == threads


def test_tracking_goes_on_with_the_openings_decoder_or_decodes_the_opening_again(tmp_path):
    path = write_take(tmp_path / "front.mp4", "front", frames=60, fps=10.0)
    info, settings = read_info(str(path)), Settings()
    kept = read_opening(info, "front", settings)
    again = dataclasses.replace(read_opening(info, "front", settings), rest=None)
    assert kept.rest is not None and len(kept.detections) == 40    # 4 s at 10 frames/s
    with_rest, _ = views.track_take(info, "front", settings, opening=kept)
    reopened, _ = views.track_take(info, "front", settings, opening=again)
    assert with_rest.xy.shape == (60, 15, 2)
    np.testing.assert_array_equal(with_rest.state, reopened.state)
    np.testing.assert_array_equal(with_rest.xy, reopened.xy)
