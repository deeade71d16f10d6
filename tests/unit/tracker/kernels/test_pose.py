"""tracker.kernels.pose: the pose solve recovers a known pose."""

import numpy as np
from scipy.spatial.transform import Rotation

from tests.unit.tracker.kernels.poses import fk, random_pose
from tracker.kernels.kinematics import marker_positions
from tracker.kernels.pose import solve_pose
from tracker.tracking.records import new_markers
from tracker.tracking.settings import TrackerSettings, kernel_settings


def test_pose_solve_recovers_a_known_pose():
    sk, arr, root, quats, rng = random_pose(3)
    seg = np.repeat(np.arange(arr.n_segments), 3).astype(np.int64)
    off = rng.normal(0, 0.08, (len(seg), 3))
    rot, start, _ = fk(arr, root, quats)
    z = np.empty((len(seg), 3))
    marker_positions(start, rot, arr.body, seg, off, z)
    noisy_root = root + 0.01
    noisy_q = Rotation.from_rotvec(
        Rotation.from_quat(quats, scalar_first=True).as_rotvec()
        + rng.normal(0, 0.03, (arr.n_bodies, 3))
    ).as_quat(scalar_first=True)
    free = np.full_like(arr.limits, 0.0)
    free[:, :, 0], free[:, :, 1] = -10, 10
    rot2, start2, end2 = np.empty_like(rot), np.empty_like(start), np.empty_like(start)
    kcfg = kernel_settings(TrackerSettings(n_iter=8, damping=1e-9, limit_weight=1.0), 100.0)
    pairs = np.arange(len(seg), dtype=np.int64)
    mk = new_markers(len(seg))._replace(seg=seg, off=off)
    sk_free = arr.for_kernels()._replace(limits=free)
    cost = solve_pose(noisy_root, noisy_q, sk_free, mk, pairs, z, kcfg.solve, rot2, start2, end2)
    assert cost < 1e-12
    np.testing.assert_allclose(start2, start, atol=1e-6)
