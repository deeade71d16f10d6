"""tracker.kernels.frame: the constant-velocity prediction, the oracle's association and
the coverage of segments (COV)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests.unit.tracker.kernels.poses import fk
from tracker.body.model import SkeletonArrays
from tracker.body.template import load_template
from tracker.kernels.frame import cover_segments, predict_frame, true_pairs
from tracker.kernels.geometry import bone_distances
from tracker.tracking.records import Buffers, Motion, new_markers


@pytest.fixture(scope="module")
def male():
    arr = SkeletonArrays.from_skeleton(load_template("human_male").skeleton())
    # a body with a real range about x (not a root), to swing against its limit
    b = next(b for b in range(1, arr.n_bodies) if arr.limits[b, 0, 1] > 0.3)
    return arr, b


def _quats(arr, b, angle):
    q = np.tile([1.0, 0.0, 0.0, 0.0], (arr.n_bodies, 1))
    q[b] = Rotation.from_rotvec([angle, 0.0, 0.0]).as_quat(scalar_first=True)
    return q


def _predict(arr, prev, now):
    """The quaternions predicted from the pose ``prev`` one frame ago and ``now``."""
    motion = Motion(
        root=np.zeros(3), quats=now.copy(), prev_root=np.zeros(3), prev_quats=prev.copy(),
        moving=np.ones(arr.n_bodies, dtype=bool), last_refit=np.array([-(10**9)]),
        covered_at=np.full(arr.n_segments, -(10**9)),
    )  # fmt: skip
    buf = Buffers(rot=np.empty((arr.n_bodies, 3, 3)), start=np.empty((arr.n_segments, 3)),
                  end=np.empty((arr.n_segments, 3)), pred=np.zeros((4, 3)))  # fmt: skip
    predict_frame(motion, arr.for_kernels(), new_markers(4), np.zeros((0, 3)), buf, 0.3)
    return motion.quats


def test_a_body_turning_within_its_limits_is_extrapolated_at_constant_velocity(male):
    arr, b = male
    hi = arr.limits[b, 0, 1]
    out = _predict(arr, _quats(arr, b, hi - 0.3), _quats(arr, b, hi - 0.2))
    np.testing.assert_allclose(out[b], _quats(arr, b, hi - 0.1)[b], atol=1e-12)


def test_a_body_is_not_extrapolated_far_out_of_its_joint_limits(male):
    arr, b = male
    hi = arr.limits[b, 0, 1]
    now = _quats(arr, b, hi - 0.05)
    out = _predict(arr, _quats(arr, b, hi - 0.45), now)  # would end 0.35 rad out
    np.testing.assert_array_equal(out[b], now[b])


def test_a_body_turning_at_its_limit_is_extrapolated_a_little_past_it(male):
    arr, b = male
    hi = arr.limits[b, 0, 1]
    out = _predict(arr, _quats(arr, b, hi - 0.1), _quats(arr, b, hi))
    np.testing.assert_allclose(out[b], _quats(arr, b, hi + 0.1)[b], atol=1e-12)


def test_a_body_outside_its_limits_is_extrapolated_back_towards_them(male):
    arr, b = male
    hi = arr.limits[b, 0, 1]
    out = _predict(arr, _quats(arr, b, hi + 0.4), _quats(arr, b, hi + 0.3))
    np.testing.assert_allclose(out[b], _quats(arr, b, hi + 0.2)[b], atol=1e-12)


def test_the_oracle_pairs_observations_of_markers_in_use_with_their_slots():
    mk = new_markers(5)
    mk.seg[[0, 2, 3]] = 1
    obs, slots = true_pairs(np.array([3, -1, 2, 4, 0, -2]), mk)
    assert obs.tolist() == [0, 2, 4]  # the ghosts (< 0) and marker 4 (not in use) stay out
    assert slots.tolist() == [3, 2, 0]


def test_a_segment_is_covered_by_a_labeled_marker_on_its_surface_whichever_holds_it(male):
    arr, _ = male
    rest = np.tile([1.0, 0.0, 0.0, 0.0], (arr.n_bodies, 1))
    _, start, end = fk(arr, np.zeros(3), rest)
    s = 5
    axis = (end[s] - start[s]) / np.linalg.norm(end[s] - start[s])
    side = np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0.0, 0.0])
    z = 0.5 * (start[s] + end[s]) + arr.widths[s] * side / np.linalg.norm(side)
    covered_at = np.full(arr.n_segments, -1)
    holder = 0  # the marker is attached to another segment
    row = bone_distances(z[None], start, end, arr.widths)[0][0]
    cover_segments(row, holder, arr.widths, 0.01, 7,
                   covered_at)  # fmt: skip
    assert covered_at[s] == 7 and covered_at[holder] == 7
    far = z + 0.5 * side / np.linalg.norm(side)
    covered_at[:] = -1
    row = bone_distances(far[None], start, end, arr.widths)[0][0]
    cover_segments(row, holder, arr.widths, 0.01, 7,
                   covered_at)  # fmt: skip
    assert covered_at[s] == -1 and covered_at[holder] == 7
