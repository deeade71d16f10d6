"""The tracker's per-frame pose solves: Levenberg-Marquardt on the marker residuals plus
l(C_t) (Eq. 3's f-hat), optionally pulled into the unlabeled points."""

import numpy as np
from numba import njit

from tracker.kernels.cloud import cloud_normal_equations
from tracker.kernels.kinematics import apply_increment, forward_kinematics
from tracker.kernels.solve import (
    limit_cost,
    marker_cost,
    marker_normal_equations,
    step_scale,
    tree_cholesky_solve,
)


@njit(cache=True)
def refit_pose(root, quats, sk, mk, pair_mk, pair_z, obs, free, solve, rot, start, end):
    """Levenberg-Marquardt on the labeled markers' residuals (Huber-weighted) plus l(C_t)
    plus ``solve.cloud_weight`` times the cylinder-surface distance of the unlabeled
    observations (``free``), which pulls a limb that lost its markers back into the points
    nothing explains, so they can be re-acquired. A step is taken only if it lowers the
    cost, else the damping grows. ``sk`` is the :class:`~tracker.body.model.KernelSkeleton`,
    ``mk`` the :class:`~tracker.tracking.records.MarkerState`, ``solve`` a
    :class:`~tracker.tracking.records.PoseSolve`. Updates root and quats in place; returns
    the cost."""
    parent, body, bones, body_parent, anc = sk.parent, sk.body, sk.bones, sk.body_parent, sk.anc
    limits, limit_weight, huber, damping = sk.limits, solve.limit_weight, solve.huber, solve.damping
    mk_seg, mk_off, scale, cloud_weight = mk.seg, mk.off, solve.scale, solve.cloud_weight
    n = 3 + 3 * quats.shape[0]
    h = np.empty((n, n))
    h0 = np.empty((n, n))
    g = np.empty(n)
    g0 = np.empty(n)
    dx = np.empty(n)
    t_root = np.empty(3)
    t_quats = np.empty_like(quats)
    lam = damping
    # the per-frame solve has no unlabeled points: not calling the cloud term at all saves
    # its calls' reference counts (the cost is c + 0.0 = c either way)
    pull = obs.shape[0] > 0

    def total(r_, q_):
        forward_kinematics(r_, q_, parent, body, bones, rot, start, end)
        c = marker_cost(start, rot, body, mk_seg, mk_off, pair_mk, pair_z, huber)
        c += limit_cost(q_, rot, body_parent, limits, limit_weight, h, g, False)
        if not pull:
            return c
        return c + cloud_normal_equations(
            obs, free, r_, start, end, rot, sk, scale, cloud_weight, h, g, False
        )

    # rot, start and end always hold the pose last passed to total(): the current one,
    # except after a rejected trial, when forward kinematics runs again
    cost = total(root, quats)
    current = True
    for _ in range(solve.n_iter):
        h0[:, :] = 0.0
        g0[:] = 0.0
        marker_normal_equations(
            root, start, rot, sk, mk_seg, mk_off, pair_mk, pair_z, huber, h0, g0
        )
        limit_cost(quats, rot, body_parent, limits, limit_weight, h0, g0, True)
        if pull:
            cloud_normal_equations(
                obs, free, root, start, end, rot, sk, scale, cloud_weight, h0, g0, True
            )
        accepted = False
        for _attempt in range(solve.attempts):
            h[:, :] = h0
            for i in range(n):
                h[i, i] += lam
                g[i] = -g0[i]
            tree_cholesky_solve(h, g, anc, dx)
            t_root[:] = root
            t_quats[:, :] = quats
            if not current:
                forward_kinematics(root, quats, parent, body, bones, rot, start, end)
            shrink = step_scale(dx, solve.max_shift, solve.max_turn)
            apply_increment(t_root, t_quats, rot, body_parent, dx, shrink)
            trial = total(t_root, t_quats)
            current = trial <= cost
            if current:
                root[:] = t_root
                quats[:, :] = t_quats
                cost = trial
                lam = max(damping, lam / solve.damping_down)
                accepted = True
                break
            lam *= solve.damping_up
        if not accepted:
            break
    if not current:
        forward_kinematics(root, quats, parent, body, bones, rot, start, end)
    return cost


@njit(cache=True)
def solve_pose(root, quats, sk, mk, pair_mk, pair_z, solve, rot, start, end):
    """Levenberg-Marquardt on the marker residuals (Huber-weighted) plus l(C_t) (see
    :func:`refit_pose`, here without unlabeled points: ``solve.cloud_weight`` is 0). Updates
    root and quats in place and returns Eq. 3's f-hat (plain squared residuals plus l(C_t))
    at the result."""
    none = np.zeros((0, 3))
    refit_pose(
        root, quats, sk, mk, pair_mk, pair_z, none, np.zeros(0, dtype=np.bool_), solve, rot,
        start, end,
    )  # fmt: skip
    h = np.empty((1, 1))
    g = np.empty(1)
    plain = marker_cost(start, rot, sk.body, mk.seg, mk.off, pair_mk, pair_z, 0.0)
    return plain + limit_cost(
        quats, rot, sk.body_parent, sk.limits, solve.limit_weight, h, g, False
    )
