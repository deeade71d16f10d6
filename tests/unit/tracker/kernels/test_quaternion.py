"""tracker.kernels.quaternion: the analytic left Jacobian inverse against finite differences."""

import numpy as np
from scipy.spatial.transform import Rotation

from tests.unit.tracker.kernels.poses import numeric_jacobian
from tracker.kernels.quaternion import left_jacobian_inverse_rows


def test_left_jacobian_inverse_matches_finite_differences():
    rng = np.random.default_rng(2)
    for phi in [rng.normal(0, 1, 3), np.array([1e-6, 0, 2e-6]), np.array([0, 2.9, 0.1])]:
        jl = np.reshape(left_jacobian_inverse_rows(*phi), (3, 3))  # its rows, in order
        qphi = Rotation.from_rotvec(phi)

        def log_of(u, qphi=qphi):
            return (Rotation.from_rotvec(u) * qphi).as_rotvec()

        num = numeric_jacobian(log_of, 3)
        np.testing.assert_allclose(jl, num, atol=1e-5)
