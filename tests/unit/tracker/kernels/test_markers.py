"""tracker.kernels.markers: when a marker near a joint moves to the bone beyond it, and
when the re-attachment after the facing window moves it."""

import numpy as np


def _hock_marker(moves_with_metatarsus, metatarsus_seen=True, frames=300):
    """A marker put on the tibia just below the hock while the hock flexes back and forth;
    returns the frame it moves to the metatarsus, or None. With ``metatarsus_seen`` False
    no marker holds the metatarsus: the tracker keeps it in its start pose while the true
    one flexes."""
    from tracker.body.model import KernelSkeleton
    from tracker.kernels.kinematics import to_local
    from tracker.kernels.markers import CONFIRMED, neighbour_moves
    from tracker.kernels.quaternion import quat_to_matrix
    from tracker.tracking.records import new_markers
    from tracker.tracking.settings import TrackerSettings, kernel_settings

    parent, body = np.array([-1, 0]), np.array([0, 1])
    widths = np.array([0.05, 0.025])
    bones = np.array([[0.0, 0.0, -0.25], [0.0, 0.0, -0.15]])
    seen = np.array([1, 1 if metatarsus_seen else 0])
    hock = np.array([0.0, 0.0, 0.25])
    start, end = np.array([[0.0, 0.0, 0.5], hock]), np.zeros((2, 3))
    rot = np.stack([np.eye(3), np.eye(3)])
    true_metatarsus = np.eye(3)
    on_metatarsus = np.array([0.027, 0.0, -0.043])
    sk = KernelSkeleton(parent, body, bones, widths, *(np.zeros(1) for _ in range(4)),
                        np.array([2, 2]))  # fmt: skip
    cfg = kernel_settings(TrackerSettings(), 100.0)
    mk, local, moved = None, np.empty(3), np.zeros(1, dtype=bool)
    pair = np.zeros(1, dtype=np.int64)
    for t in range(frames):
        half = 0.25 * np.sin(2 * np.pi * t / 100)  # +-29 degrees of flexion at 1 Hz
        quat_to_matrix(np.array([np.cos(half), 0.0, np.sin(half), 0.0]), true_metatarsus)
        if metatarsus_seen:
            rot[1] = true_metatarsus
        end[0], end[1] = hock, hock + rot[1] @ np.array([0.0, 0.0, -0.15])
        z = hock + (true_metatarsus if moves_with_metatarsus else rot[0]) @ on_metatarsus
        to_local(z, start[0], rot[0], local)
        if mk is None:
            mk = new_markers(1)
            mk.off[0], mk.seg[0], mk.state[0] = local, 0, CONFIRMED
        neighbour_moves(z[None], pair, pair, local[None], sk, mk, seen, start, end, rot, cfg,
                        moved)  # fmt: skip
        if moved[0]:
            assert mk.seg[0] == 1
            return t
        mk.off[0] += 0.05 * (local - mk.off[0])
    return None


def test_a_marker_moving_with_the_bone_across_the_joint_moves_to_it():
    # near the hock both cylinders fit the point alike; only the metatarsus keeps it still
    assert _hock_marker(moves_with_metatarsus=True) is not None


def test_a_marker_still_in_its_own_bones_frame_stays():
    assert _hock_marker(moves_with_metatarsus=False) is None


def test_a_marker_keeping_its_distance_to_the_joint_moves_to_the_unseen_bone_there():
    # no marker holds the metatarsus, so its frame tells nothing; the marker's distance to
    # the hock stays put while it turns in the tibia's frame
    assert _hock_marker(moves_with_metatarsus=True, metatarsus_seen=False) is not None


def test_a_marker_still_in_its_own_bones_frame_stays_though_the_bone_beyond_is_unseen():
    assert _hock_marker(moves_with_metatarsus=False, metatarsus_seen=False) is None


def _knee_marker(below_knee: float, frames: int = 30, shank_held: bool = False):
    """A marker the start put on the thigh, observed for ``frames`` frames at
    ``below_knee`` metres along the shank from the knee, on the shank's skin (a thigh
    capsule's cap covers it as well); with ``shank_held`` a second marker, on the shank
    from the start, is observed in every frame too. Returns how many moved, the marker
    state after :func:`~tracker.kernels.markers.reattach_by_side` over those frames and
    the first marker's observations relative to the knee."""
    from tracker.body.model import KernelSkeleton
    from tracker.kernels.markers import CONFIRMED, reattach_by_side
    from tracker.tracking.records import new_markers

    parent, body = np.array([-1, 0]), np.array([0, 1])
    widths = np.array([0.06, 0.04])
    bones = np.array([[0.0, 0.0, -0.45], [0.0, 0.0, -0.40]])  # thigh, then shank, hip at 0
    sk = KernelSkeleton(parent, body, bones, widths, *(np.zeros(1) for _ in range(4)),
                        np.array([2, 2]))  # fmt: skip
    rng = np.random.default_rng(0)
    knee = np.array([0.0, 0.0, -0.45])
    points = knee + np.array([0.04, 0.0, -below_knee]) + rng.normal(0, 0.002, (frames, 3))
    per_frame = 2 if shank_held else 1
    cloud = np.zeros((frames, per_frame, 3))
    cloud[:, 0] = points
    if shank_held:
        cloud[:, 1] = knee + np.array([-0.04, 0.0, -0.2])
    ids = np.tile(np.arange(per_frame), frames)
    offsets = np.arange(frames + 1) * per_frame
    roots = np.zeros((frames, 3))
    quats = np.zeros((frames, 2, 4))
    quats[:, :, 0] = 1.0
    mk = new_markers(2)
    mk.seg[0], mk.state[0], mk.off[0] = 0, CONFIRMED, points[0]  # in the thigh's frame
    mk.seg[1], mk.state[1], mk.off[1] = 1, CONFIRMED, cloud[0, 1 % per_frame] - knee
    rot, start, end = np.empty((2, 3, 3)), np.empty((2, 3)), np.empty((2, 3))
    moved = reattach_by_side(cloud.reshape(-1, 3), offsets, ids, roots, quats, 0, frames, sk,
                             mk, 20, 0.6, rot, start, end)  # fmt: skip
    return moved, mk, points - knee


def test_a_marker_on_the_side_of_a_held_shank_moves_there_with_its_mean_position():
    moved, mk, local = _knee_marker(below_knee=0.05, shank_held=True)
    assert moved == 1 and mk.seg[0] == 1
    np.testing.assert_allclose(mk.off[0], local.mean(axis=0), atol=1e-12)
    np.testing.assert_array_equal(mk.anchor[0], mk.off[0])


def test_a_marker_moving_to_a_shank_no_marker_held_takes_its_last_position():
    # the shank's frame was never tracked in the window: only the last frame's pose counts
    moved, mk, local = _knee_marker(below_knee=0.05)
    assert moved == 1 and mk.seg[0] == 1
    np.testing.assert_allclose(mk.off[0], local[-1], atol=1e-12)
    np.testing.assert_array_equal(mk.anchor[0], mk.off[0])


def test_a_marker_on_its_own_bones_side_stays():
    moved, mk, _ = _knee_marker(below_knee=-0.10)  # 10 cm above the knee: the thigh's side
    assert moved == 0 and mk.seg[0] == 0


def test_a_marker_seen_too_few_frames_stays():
    moved, mk, _ = _knee_marker(below_knee=0.05, frames=19)  # at least 20 asked for
    assert moved == 0 and mk.seg[0] == 0
