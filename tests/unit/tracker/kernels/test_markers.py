"""tracker.kernels.markers: when a marker near a joint moves to the bone beyond it."""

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
