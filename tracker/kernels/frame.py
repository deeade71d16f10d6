"""One frame of tracking: prediction, then everything after the assignment."""

import numpy as np
from numba import njit

from tracker.kernels.geometry import best_surface, cylinder_error
from tracker.kernels.kinematics import forward_kinematics, marker_positions
from tracker.kernels.markers import CONFIRMED, update_markers
from tracker.kernels.pose import refit_pose, solve_pose
from tracker.kernels.quaternion import quat_multiply


@njit(cache=True)
def predict_frame(motion, sk, mk, obs, buf):
    """Extrapolate C_t at constant velocity (bodies not seen last frame hold their pose
    relative to the parent), predict every marker, and return the squared distances of
    observations to the markers in use, (n_obs, n_in_use), with the slots in use.
    ``motion``, ``mk`` and ``buf`` are the :class:`~tracker.tracking.records.Motion`,
    :class:`~tracker.tracking.records.MarkerState` and
    :class:`~tracker.tracking.records.Buffers`; ``sk`` the
    :class:`~tracker.body.model.KernelSkeleton`."""
    root, quats, prev_root, prev_quats, moving, _ = motion
    rot, start, end, pred = buf
    q = np.empty(4)
    d = np.empty(4)
    conj = np.empty(4)
    for i in range(3):
        r = 2.0 * root[i] - prev_root[i]
        prev_root[i] = root[i]
        root[i] = r
    for b in range(quats.shape[0]):
        if moving[b]:
            conj[0] = prev_quats[b, 0]
            conj[1], conj[2], conj[3] = -prev_quats[b, 1], -prev_quats[b, 2], -prev_quats[b, 3]
            quat_multiply(conj, quats[b], d)
            quat_multiply(quats[b], d, q)
            n = np.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
        else:
            q[:] = quats[b]
            n = 1.0
        for i in range(4):
            prev_quats[b, i] = quats[b, i]
            quats[b, i] = q[i] / n
    forward_kinematics(root, quats, sk.parent, sk.body, sk.bones, rot, start, end)
    marker_positions(start, rot, sk.body, mk.seg, mk.off, pred)
    in_use = np.flatnonzero(mk.seg >= 0)
    d2 = np.empty((obs.shape[0], in_use.shape[0]))
    for i in range(obs.shape[0]):
        for j in range(in_use.shape[0]):
            k = in_use[j]
            d2[i, j] = min(
                1.0,
                (obs[i, 0] - pred[k, 0]) ** 2
                + (obs[i, 1] - pred[k, 1]) ** 2
                + (obs[i, 2] - pred[k, 2]) ** 2,
            )
    return d2, in_use


@njit(cache=True)
def finish_frame(t, obs, pair_obs, pair_mk, motion, sk, mk, cfg, buf, base, identities, terms):
    """Everything after the association of frame t: solve C_t (pairs still farther than
    the gate after the solve were wrong: solve again without them), pull uncovered limbs
    into unlabeled points now and then, update the markers, and write the frame's f-hat,
    CY, UO, COV and identities (at ``base`` + observation index). The records are those of
    :func:`predict_frame`; ``cfg`` is the :class:`~tracker.tracking.records.KernelSettings`."""
    root, quats, prev_root, prev_quats, moving, _ = motion
    rot, start, end, pred = buf
    r0 = root.copy()
    q0 = quats.copy()
    fhat = 0.0
    for attempt in range(2):
        pz = np.empty((pair_obs.shape[0], 3))
        for n in range(pair_obs.shape[0]):
            pz[n] = obs[pair_obs[n]]
        fhat = solve_pose(root, quats, sk, mk, pair_mk, pz, cfg.solve, rot, start, end)
        marker_positions(start, rot, sk.body, mk.seg, mk.off, pred)
        good = np.empty(pair_obs.shape[0], dtype=np.bool_)
        for n in range(pair_obs.shape[0]):
            k, i = pair_mk[n], pair_obs[n]
            e = (pred[k, 0] - obs[i, 0]) ** 2 + (pred[k, 1] - obs[i, 1]) ** 2
            good[n] = e + (pred[k, 2] - obs[i, 2]) ** 2 < cfg.gate * cfg.gate
        if good.all() or attempt == 1:
            if not good.all():
                pair_obs, pair_mk = pair_obs[good], pair_mk[good]
            break
        pair_obs, pair_mk = pair_obs[good], pair_mk[good]
        root[:] = r0
        quats[:, :] = q0
    if pair_mk.shape[0] < cfg.min_pairs:  # nothing to go on: hold still rather than drift
        prev_root[:] = root
        prev_quats[:, :] = quats
    moving[:] = False
    for n in range(pair_mk.shape[0]):
        b = sk.body[mk.seg[pair_mk[n]]]
        for m in range(sk.anc.shape[1]):
            if sk.anc[b, m] < 0:
                break
            moving[sk.anc[b, m]] = True

    ns = start.shape[0]
    if t - motion.last_refit[0] >= cfg.refit_every and obs.shape[0] > pair_obs.shape[0]:
        # unlabeled points near the body (within refit_reach of a cylinder surface) that no
        # marker explains: a limb is probably off; pull it towards them
        free = np.ones(obs.shape[0], dtype=np.bool_)
        for n in range(pair_obs.shape[0]):
            free[pair_obs[n]] = False
        near = 0
        for i in range(obs.shape[0]):
            if free[i]:
                _, err = best_surface(obs[i], start, end, sk.widths)
                if err < cfg.refit_reach:
                    near += 1
                else:
                    free[i] = False
        if near > 0:
            pz = np.empty((pair_obs.shape[0], 3))
            for n in range(pair_obs.shape[0]):
                pz[n] = obs[pair_obs[n]]
            refit_pose(root, quats, sk, mk, pair_mk, pz, obs, free, cfg.refit, rot, start, end)
            motion.last_refit[0] = t
    update_markers(t, obs, pair_obs, pair_mk, sk, mk, cfg, buf)

    labeled = 0
    for n in range(pair_mk.shape[0]):
        k = pair_mk[n]
        if mk.state[k] == CONFIRMED:
            identities[base + pair_obs[n]] = mk.ids[k]
            labeled += 1
    covered = np.zeros(ns, dtype=np.bool_)
    for k in range(mk.seg.shape[0]):
        if mk.state[k] == CONFIRMED and mk.last[k] > t - cfg.memory:
            covered[mk.seg[k]] = True
    terms[t, 0] = fhat
    terms[t, 1] = cylinder_error(obs, start, end, sk.widths, cfg.cy_cap)
    terms[t, 2] = 1.0 - labeled / obs.shape[0] if obs.shape[0] else 0.0
    terms[t, 3] = 1.0 - covered.sum() / ns
    return pair_mk.shape[0]
