"""Hidden lamps carried by a partner on the same rigid part (core.reconstruct.carry)."""
import numpy as np
from front_view import projected_takes, turning_body

from lampcap.core.lamps import LAMP_INDEX
from lampcap.core.reconstruct import perspective
from lampcap.core.reconstruct.carry import carry_hidden, frame_with_hidden
from lampcap.core.synth.camera import project, standard_rig


def _walking_forward(frames: int) -> np.ndarray:
    """A T-pose stepping 2 cm forward (-Y) per frame."""
    joints = turning_body(np.zeros(frames))
    joints[..., 1] -= 0.02 * np.arange(frames)[:, None]
    return joints


def test_a_hidden_waist_moves_with_the_hip_seen_beside_it():
    """The right take hides the waist for 10 frames while the body steps forward: carried by
    hip.R (seen with it at frame 10), it lands within 1 px of its true pixel (measured 0.8:
    the hip is nearer the camera); held, it would stay where it was last seen (here: never
    before, so unknown)."""
    frames = 20
    xy, _ = project(standard_rig(320, 240)["right"], _walking_forward(frames))
    seen = np.ones((frames, 15), bool)
    waist = LAMP_INDEX["waist"]
    seen[:10, waist] = False
    hidden = np.where(seen[..., None], xy, np.nan)
    filled, done = carry_hidden(hidden, seen, ("waist",))
    assert done[:10, waist].all()
    assert np.abs(filled[:10, waist] - xy[:10, waist]).max() < 1.0    # px


def test_a_side_camera_fits_its_origin_to_a_base_frame_that_hides_the_waist():
    """The camera's origin across the image is the base waist's pixel. Hidden there, the waist
    carried by the hip puts it within 1 px (measured 0.8); its nearest sighting, 10 frames
    (20 cm) later, would put it 25 px off (8 cm of forward-back on every lamp)."""
    frames = 20
    xy, _ = project(standard_rig(320, 240)["right"], _walking_forward(frames))
    seen = np.ones((frames, 15), bool)
    seen[:10, LAMP_INDEX["waist"]] = False
    at = frame_with_hidden(np.where(seen[..., None], xy, np.nan), seen, 0, max_gap=60)
    view = perspective.fit_view(at, 320, 240, 40.0, 1.7)
    true_x = xy[0, LAMP_INDEX["waist"], 0]
    assert abs(view.across0 - true_x) < 1.0
    assert abs(xy[10, LAMP_INDEX["waist"], 0] - true_x) > 20      # the nearest sighting


def test_a_take_that_fades_in_fits_its_camera_to_the_first_sightings():
    """Frame 0 shows nothing (the take fades in from black until frame 6): later=True (the
    front's camera) puts the lamps a view is fitted to at their first sighting, and the camera
    fitted there is the one fitted to frame 6 (it was NaN: so was every joint); the others,
    never seen before, stay unknown."""
    frames = 20
    xy, _ = project(standard_rig(320, 240)["front"], _walking_forward(frames))
    seen = np.ones((frames, 15), bool)
    seen[:6] = False
    hidden = np.where(seen[..., None], xy, np.nan)
    side = frame_with_hidden(hidden, seen, 0, max_gap=60)      # a side camera: the waist only
    np.testing.assert_array_equal(side[LAMP_INDEX["waist"]], xy[6, LAMP_INDEX["waist"]])
    assert np.isnan(np.delete(side, LAMP_INDEX["waist"], axis=0)).all()
    at = frame_with_hidden(hidden, seen, 0, max_gap=60, later=True)
    fitted = [LAMP_INDEX[n] for n in ("head", "waist", "ankle.R", "ankle.L")]
    np.testing.assert_array_equal(at[fitted], xy[6, fitted])
    assert np.isnan(np.delete(at, fitted, axis=0)).all()
    assert perspective.fit_view(at, 320, 240, 40.0, 1.7) == perspective.fit_view(
        xy[6], 320, 240, 40.0, 1.7)


def _leaning(frames: int, degrees: float) -> np.ndarray:
    """A T-pose whose upper body leans forward about the waist, 0 to `degrees` over the take."""
    joints = turning_body(np.zeros(frames))
    waist = joints[0, LAMP_INDEX["waist"]]
    upper = [LAMP_INDEX[n] for n in ("head", "neck", "shoulder.R", "shoulder.L", "elbow.R",
                                     "elbow.L", "wrist.R", "wrist.L")]
    for k, a in enumerate(np.radians(np.linspace(0.0, degrees, frames))):
        rot = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
        joints[k, upper] = (joints[k, upper] - waist) @ rot.T + waist   # +Y up -> forward -Y
    return joints


def test_a_neck_both_side_takes_hide_is_read_where_the_shoulders_carry_it():
    """The upper body leans 40 degrees forward while both side takes lose the neck (frames
    5-19) but see the shoulders. Carried by the near shoulder, the neck keeps the shoulder
    bones within 8 degrees of the truth (measured 7.2; the spine 2.9, as the lean turns the
    neck about the shoulders, 0.2 without); left to the front take's foreshortening, they are
    off by up to 13.2."""
    from unittest import mock

    from lampcap.core.lamps import BONE_INDEX
    from lampcap.core.metrics import bone_direction_errors
    from lampcap.core.reconstruct import fused

    frames = 20
    truth = _leaning(frames, -40.0)
    tracks, views, warps, sides = projected_takes(truth, {"left": ("neck", 5),
                                                          "right": ("neck", 5)})
    shoulders = [BONE_INDEX["shoulder.R"], BONE_INDEX["shoulder.L"]]
    worst = {}
    for lamps in (fused.SIDE_CARRIED, ()):
        with mock.patch.object(fused, "SIDE_CARRIED", lamps):
            result = fused.fused_joints(tracks["front"].xy, sides, views, warps, base_frame=0)
        worst[lamps] = np.nanmax(bone_direction_errors(result["joints"], truth)[:, shoulders])
    assert worst[fused.SIDE_CARRIED] < 8.0
    assert worst[()] > 12.0
