"""The frame loop: prediction, the gated association, the solve and everything after it,
frame after frame until the recording ends or the tracker must start again."""

import numpy as np
from numba import njit

from tracker.kernels import no_refcount
from tracker.kernels.assign import gated_pairs
from tracker.kernels.clock import lap, ticks
from tracker.kernels.geometry import best_marked_surface, bone_distances, cylinder_error
from tracker.kernels.kinematics import forward_kinematics, marker_positions
from tracker.kernels.markers import CONFIRMED, adopt_true_markers, update_markers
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
    root, quats, prev_root, prev_quats, moving, _, _ = motion
    rot, start, end, pred, _ = buf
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


@no_refcount
def cover_segments(dist_row, own, widths, tolerance, t, covered_at):
    """A labeled observation of a marker on segment ``own``, at distances ``dist_row`` from
    the bones, covers at frame t that segment and every segment whose cylinder surface it
    lies within ``tolerance`` of (``covered_at``: the last frame each segment was covered).
    COV asks whether the tracked markers still sit on a segment, not which of two
    neighbours the tracker attached one to: a marker at a joint, or on a short bone beside
    a long one, fits both, and which one holds it is a coin toss that must not decide a
    skeleton's loss."""
    covered_at[own] = t
    for s in range(dist_row.shape[0]):
        if abs(dist_row[s] - widths[s]) < tolerance:
            covered_at[s] = t


@njit(cache=True)
def finish_frame(
    t, obs, pair_obs, pair_mk, motion, sk, mk, cfg, buf, base, identities, segments, terms, truth
):
    """Everything after the association of frame t: solve C_t (pairs still farther than
    the gate after the solve were wrong: solve again without them), pull uncovered limbs
    into unlabeled points now and then, update the markers, and write the frame's f-hat,
    CY, UO, COV (:func:`cover_segments`), identities and the segments their markers sit on
    (at ``base`` + observation index).
    The records are those of :func:`predict_frame`; ``cfg`` is the
    :class:`~tracker.tracking.records.KernelSettings`.
    ``truth`` = (true marker of each observation, segment of each true marker): with
    ``cfg.oracle`` the true markers not yet in use are adopted, else both are empty."""
    root, quats, prev_root, prev_quats, moving, _, _ = motion
    rot, start, end, pred, clock = buf
    tick = ticks()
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
    tick = lap(clock, 2, tick)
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
                _, err = best_marked_surface(obs[i], start, end, sk.widths, sk.marker_limit)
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
    tick = lap(clock, 3, tick)
    dist = bone_distances(obs, start, end)  # the pose is final from here on
    update_markers(t, obs, dist, pair_obs, pair_mk, sk, mk, cfg, buf)
    if cfg.oracle:
        adopt_true_markers(t, obs, truth[0], truth[1], sk, mk, buf)
    tick = lap(clock, 4, tick)

    labeled = 0
    covered_at = motion.covered_at
    for n in range(pair_mk.shape[0]):
        k = pair_mk[n]
        if mk.state[k] == CONFIRMED:
            identities[base + pair_obs[n]] = mk.ids[k]
            segments[base + pair_obs[n]] = mk.seg[k]
            labeled += 1
            cover_segments(dist[pair_obs[n]], mk.seg[k], sk.widths, cfg.surface_tolerance, t,
                           covered_at)  # fmt: skip
    covered = 0
    marked = 0  # COV counts the segments that carry markers (a marker set may leave some)
    for s in range(ns):
        if sk.marker_limit[s] > 0:
            marked += 1
            if covered_at[s] > t - cfg.memory:
                covered += 1
    terms[t, 0] = min(fhat, cfg.fhat_cap)
    terms[t, 1] = cylinder_error(dist, sk.widths, cfg.cy_cap)
    terms[t, 2] = 1.0 - labeled / obs.shape[0] if obs.shape[0] else 0.0
    terms[t, 3] = 1.0 - covered / marked if marked else 0.0
    lap(clock, 5, tick)
    return pair_mk.shape[0]


@njit(cache=True)
def associate(d2, in_use, mk, t, cfg):
    """Observation and marker slot of every pair of frame t: the gated assignment
    (:func:`~tracker.kernels.assign.gated_pairs`, leaving a point or a marker unpaired
    costs the gate squared, so no pair beyond the gate displaces one within it); then
    markers unseen for more than ``cfg.reacquire_after`` frames get a second chance at the
    points left over, with the wider ``cfg.reacquire_gate`` (a held limb is farther from
    where it really is). Wrong second-chance pairs are dropped after the solve
    (:func:`finish_frame`)."""
    if d2.shape[0] == 0 or d2.shape[1] == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    pair_obs, cols = gated_pairs(d2, cfg.gate)
    pair_mk = in_use[cols]
    lost = np.empty(in_use.shape[0], dtype=np.bool_)
    for j in range(in_use.shape[0]):
        k = in_use[j]
        lost[j] = mk.state[k] == CONFIRMED and mk.last[k] < t - cfg.reacquire_after
    lost[cols] = False
    lost_j = np.flatnonzero(lost)
    left = np.ones(d2.shape[0], dtype=np.bool_)
    left[pair_obs] = False
    left_i = np.flatnonzero(left)
    if lost_j.shape[0] == 0 or left_i.shape[0] == 0:
        return pair_obs, pair_mk
    sub = np.empty((left_i.shape[0], lost_j.shape[0]))
    for a in range(left_i.shape[0]):
        for b in range(lost_j.shape[0]):
            sub[a, b] = d2[left_i[a], lost_j[b]]
    r2, c2 = gated_pairs(sub, cfg.reacquire_gate)
    return (np.concatenate((pair_obs, left_i[r2])),
            np.concatenate((pair_mk, in_use[lost_j[c2]])))  # fmt: skip


@njit(cache=True)
def true_pairs(obs_labels, mk):
    """The oracle's association: every observation of a true marker in use, paired with
    that marker's slot (slot = true marker index)."""
    n = 0
    pair_obs = np.empty(obs_labels.shape[0], dtype=np.int64)
    for i in range(obs_labels.shape[0]):
        m = obs_labels[i]
        if 0 <= m < mk.seg.shape[0] and mk.seg[m] >= 0:
            pair_obs[n] = i
            n += 1
    pair_obs = pair_obs[:n]
    return pair_obs, obs_labels[pair_obs]


@njit(cache=True)
def track_frame(t, frames, motion, sk, mk, cfg, buf, identities, segments, terms):
    """Track frame t of ``frames`` (a :class:`~tracker.tracking.records.Frames`): predict,
    associate, solve, update the markers, write the frame's identities (and the segment of
    each labeling marker into ``segments``) and terms. A point
    written twice in a frame is one observation: the tracker sees it once, and the repeat
    stays unlabeled (it must not become a second marker). Returns the observations seen
    and the pairs used."""
    a, b = frames.offsets[t], frames.offsets[t + 1]
    tick = ticks()
    if not frames.has_repeat[t]:
        obs = np.ascontiguousarray(frames.points[a:b])
        d2, in_use = predict_frame(motion, sk, mk, obs, buf)
        tick = lap(buf.clock, 0, tick)
        if cfg.oracle:
            labels = frames.labels[a:b]
            pair_obs, pair_mk = true_pairs(labels, mk)
        else:
            labels = frames.labels
            pair_obs, pair_mk = associate(d2, in_use, mk, t, cfg)
        lap(buf.clock, 1, tick)
        n_pairs = finish_frame(t, obs, pair_obs, pair_mk, motion, sk, mk, cfg, buf, a,
                               identities, segments, terms,
                               (labels, frames.label_segment))  # fmt: skip
        return obs.shape[0], n_pairs
    rows = a + np.flatnonzero(~frames.repeated[a:b])
    obs = np.empty((rows.shape[0], 3))
    for n in range(rows.shape[0]):
        obs[n] = frames.points[rows[n]]
    out_ids = np.full(rows.shape[0], -1, dtype=np.int64)
    out_segs = np.full(rows.shape[0], -1, dtype=np.int16)
    d2, in_use = predict_frame(motion, sk, mk, obs, buf)
    tick = lap(buf.clock, 0, tick)
    if cfg.oracle:
        labels = frames.labels[rows]
        pair_obs, pair_mk = true_pairs(labels, mk)
    else:
        labels = frames.labels
        pair_obs, pair_mk = associate(d2, in_use, mk, t, cfg)
    lap(buf.clock, 1, tick)
    n_pairs = finish_frame(t, obs, pair_obs, pair_mk, motion, sk, mk, cfg, buf, 0, out_ids,
                           out_segs, terms, (labels, frames.label_segment))  # fmt: skip
    labeled = 0
    for n in range(rows.shape[0]):  # the repeats are observations left unlabeled (UO)
        identities[rows[n]] = out_ids[n]
        segments[rows[n]] = out_segs[n]
        if out_ids[n] >= 0:
            labeled += 1
    terms[t, 2] = 1.0 - labeled / (b - a)
    return obs.shape[0], n_pairs


@njit(cache=True)
def track_frames(t, frames, motion, sk, mk, cfg, buf, out, rule, loop):
    """Track frames t, t + 1, ... (:func:`track_frame`) into ``out`` = (identities, terms,
    roots, quaternions, segments) until the recording ends or the body must be found again: lost
    (``rule.lost_frames`` frames without ``cfg.min_pairs`` pairs) or partly lost (fewer
    than ``rule.bad_share`` of the observations, at most the template's marker count,
    labeled for ``loop[3]`` frames in a row), when the frame holds enough points to start
    from. ``loop`` = [lost for, bad for, good for, wait] carries over between calls.
    Returns the frame to start again at, or the number of frames when done."""
    identities, terms, roots, quats_out, segments = out
    n_t = frames.offsets.shape[0] - 1
    while t < n_t:
        n_obs = frames.offsets[t + 1] - frames.offsets[t]
        if frames.has_repeat[t]:
            n_obs -= np.count_nonzero(frames.repeated[frames.offsets[t] : frames.offsets[t + 1]])
        if loop[2] >= rule.soft_frames:
            loop[3] = rule.soft_frames
        lost = loop[0] >= rule.lost_frames or loop[1] >= loop[3]
        if lost and n_obs >= rule.enough and not cfg.oracle:  # the oracle is never lost
            return t
        _, n_pairs = track_frame(t, frames, motion, sk, mk, cfg, buf, identities, segments, terms)
        loop[0] = loop[0] + 1 if n_pairs < cfg.min_pairs else 0
        if n_pairs < rule.bad_share * min(n_obs, rule.n_template):  # ghosts aside
            loop[1], loop[2] = loop[1] + 1, 0
        else:
            loop[1], loop[2] = 0, loop[2] + 1
        roots[t] = motion.root
        quats_out[t] = motion.quats
        t += 1
    return n_t
