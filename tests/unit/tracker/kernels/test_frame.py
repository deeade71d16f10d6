"""tracker.kernels.frame: the oracle's association and the coverage of segments (COV)."""

import numpy as np
import pytest

from tests.unit.tracker.kernels.poses import fk
from tracker.body.model import SkeletonArrays
from tracker.body.template import load_template
from tracker.kernels.frame import cover_segments, true_pairs
from tracker.kernels.geometry import bone_distances
from tracker.tracking.records import new_markers


@pytest.fixture(scope="module")
def male():
    return SkeletonArrays.from_skeleton(load_template("human_male").skeleton())


def test_the_oracle_pairs_observations_of_markers_in_use_with_their_slots():
    mk = new_markers(5)
    mk.seg[[0, 2, 3]] = 1
    obs, slots = true_pairs(np.array([3, -1, 2, 4, 0, -2]), mk)
    assert obs.tolist() == [0, 2, 4]  # the ghosts (< 0) and marker 4 (not in use) stay out
    assert slots.tolist() == [3, 2, 0]


def test_a_segment_is_covered_by_a_labeled_marker_on_its_surface_whichever_holds_it(male):
    arr = male
    rest = np.tile([1.0, 0.0, 0.0, 0.0], (arr.n_bodies, 1))
    _, start, end = fk(arr, np.zeros(3), rest)
    s = 5
    axis = (end[s] - start[s]) / np.linalg.norm(end[s] - start[s])
    side = np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0.0, 0.0])
    z = 0.5 * (start[s] + end[s]) + arr.widths[s] * side / np.linalg.norm(side)
    covered_at = np.full(arr.n_segments, -1)
    holder = 0  # the marker is attached to another segment
    row = bone_distances(z[None], start, end)[0]
    cover_segments(row, holder, arr.widths, 0.01, 7,
                   covered_at)  # fmt: skip
    assert covered_at[s] == 7 and covered_at[holder] == 7
    far = z + 0.5 * side / np.linalg.norm(side)
    covered_at[:] = -1
    row = bone_distances(far[None], start, end)[0]
    cover_segments(row, holder, arr.widths, 0.01, 7,
                   covered_at)  # fmt: skip
    assert covered_at[s] == -1 and covered_at[holder] == 7
