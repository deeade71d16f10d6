"""The tracker's per-frame pose solves: Levenberg-Marquardt on the marker residuals plus
l(C_t) (Eq. 3's f-hat), optionally pulled into the unlabeled points."""

import numpy as np
from numba import njit

from tracker.kernels.cloud import cloud_normal_equations
from tracker.kernels.kinematics import apply_increment, forward_kinematics
from tracker.kernels.solve import (
    _step_scale,
    limit_cost,
    marker_cost,
    marker_normal_equations,
    tree_cholesky_solve,
)


@njit(cache=True)
def refit_pose(
    root, quats, parent, body, bones, widths, body_seg, body_parent, anc, limits, limit_weight,
    mk_seg, mk_off, pair_mk, pair_z, huber, obs, free, cloud_weight, scale, n_iter, damping,
    rot, start, end,
):  # fmt: skip
    """Levenberg-Marquardt on the labeled markers' residuals (Huber-weighted) plus l(C_t)
    plus ``cloud_weight`` times the cylinder-surface distance of the unlabeled observations
    (``free``), which pulls a limb that lost its markers back into the points nothing
    explains, so they can be re-acquired. A step is taken only if it lowers the cost, else
    the damping grows. Updates root and quats in place; returns the cost."""
    n = 3 + 3 * quats.shape[0]
    h = np.empty((n, n))
    h0 = np.empty((n, n))
    g = np.empty(n)
    g0 = np.empty(n)
    dx = np.empty(n)
    t_root = np.empty(3)
    t_quats = np.empty_like(quats)
    lam = damping

    def total(r_, q_):
        forward_kinematics(r_, q_, parent, body, bones, rot, start, end)
        c = marker_cost(start, rot, body, mk_seg, mk_off, pair_mk, pair_z, huber)
        c += limit_cost(q_, rot, body_parent, limits, limit_weight, h, g, False)
        return c + cloud_normal_equations(
            obs, free, r_, start, end, rot, widths, body, body_seg, anc, scale, cloud_weight,
            h, g, False,
        )  # fmt: skip

    cost = total(root, quats)
    for _ in range(n_iter):
        forward_kinematics(root, quats, parent, body, bones, rot, start, end)
        h0[:, :] = 0.0
        g0[:] = 0.0
        marker_normal_equations(
            root, start, rot, body, body_seg, anc, mk_seg, mk_off, pair_mk, pair_z, huber, h0, g0
        )
        limit_cost(quats, rot, body_parent, limits, limit_weight, h0, g0, True)
        cloud_normal_equations(
            obs, free, root, start, end, rot, widths, body, body_seg, anc, scale, cloud_weight,
            h0, g0, True,
        )  # fmt: skip
        accepted = False
        for _attempt in range(5):
            h[:, :] = h0
            for i in range(n):
                h[i, i] += lam
                g[i] = -g0[i]
            tree_cholesky_solve(h, g, anc, dx)
            t_root[:] = root
            t_quats[:, :] = quats
            forward_kinematics(root, quats, parent, body, bones, rot, start, end)
            apply_increment(t_root, t_quats, rot, body_parent, dx, _step_scale(dx))
            trial = total(t_root, t_quats)
            if trial <= cost:
                root[:] = t_root
                quats[:, :] = t_quats
                cost = trial
                lam = max(damping, lam / 4.0)
                accepted = True
                break
            lam *= 10.0
        if not accepted:
            break
    forward_kinematics(root, quats, parent, body, bones, rot, start, end)
    return cost


@njit(cache=True)
def solve_pose(
    root, quats, parent, body, bones, body_seg, body_parent, anc, limits, limit_weight,
    mk_seg, mk_off, pair_mk, pair_z, n_iter, damping, huber, rot, start, end,
):  # fmt: skip
    """Levenberg-Marquardt on the marker residuals (Huber-weighted) plus l(C_t) (see
    :func:`refit_pose`, here without unlabeled points). Updates root and quats in place and
    returns f-hat (plain squared residuals plus l(C_t)) at the result."""
    none = np.zeros((0, 3))
    refit_pose(
        root, quats, parent, body, bones, bones[:, 0], body_seg, body_parent, anc, limits,
        limit_weight, mk_seg, mk_off, pair_mk, pair_z, huber, none,
        np.zeros(0, dtype=np.bool_), 0.0, 1.0, n_iter, damping, rot, start, end,
    )  # fmt: skip
    h = np.empty((1, 1))
    g = np.empty(1)
    plain = marker_cost(start, rot, body, mk_seg, mk_off, pair_mk, pair_z, 0.0)
    return plain + limit_cost(quats, rot, body_parent, limits, limit_weight, h, g, False)
