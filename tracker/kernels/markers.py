"""Marker bookkeeping after each frame's solve."""

import numpy as np
from numba import njit

from tracker.kernels import no_refcount
from tracker.kernels.geometry import (
    closest_on_bone,
    joint_distance,
    nearest_marked_side,
    nearest_marked_surface,
)
from tracker.kernels.kinematics import forward_kinematics, marker_positions, to_local

FREE, TENTATIVE, CONFIRMED = 0, 1, 2


@no_refcount
def on_skin(offset, bone, width, pull, out):
    """Move a marker offset a share ``pull`` of the way onto its bone's cylinder (radius =
    muscle width): markers sit on the skin (paper, Section IV), so the skeleton settles
    inside the cloud rather than wherever the start frame put it. ``out`` may be
    ``offset``."""
    ln = np.sqrt(bone[0] ** 2 + bone[1] ** 2 + bone[2] ** 2)
    along = (offset[0] * bone[0] + offset[1] * bone[1] + offset[2] * bone[2]) / ln
    rx = offset[0] - along * bone[0] / ln  # the radial part
    ry = offset[1] - along * bone[1] / ln
    rz = offset[2] - along * bone[2] / ln
    r = np.sqrt(rx**2 + ry**2 + rz**2)
    f = 1.0 if (pull <= 0.0 or r < 1e-9) else 1.0 - pull + pull * width / r
    out[0] = along * bone[0] / ln + rx * f
    out[1] = along * bone[1] / ln + ry * f
    out[2] = along * bone[2] / ln + rz * f


@no_refcount
def _free_slot(mk_state, mk_last, t, recycle_after):
    """A free slot, else the confirmed marker lost longest (beyond ``recycle_after``)."""
    best, best_last = -1, t - recycle_after
    for k in range(mk_state.shape[0]):
        if mk_state[k] == FREE:
            return k
    for k in range(mk_state.shape[0]):
        if mk_state[k] == CONFIRMED and mk_last[k] < best_last:
            best, best_last = k, mk_last[k]
    return best


@njit(cache=True)
def neighbour_moves(obs, pair_obs, pair_mk, local_of, sk, mk, seen, start, end, rot, cfg, moved):
    """Moves each confirmed marker paired this frame (observation ``pair_obs[n]`` of marker
    ``pair_mk[n]``) to a neighbouring segment across a joint when it moves with that one:
    a marker belongs to the bone it moves with (Schubert et al. 2015). Near a joint both
    bones' cylinders fit it alike, but only in its own bone's frame does it stay put as the
    joint turns. Tracks, per marker, the mean squared change of its position in both frames
    (``mk.own_change``, ``mk.other_change`` over ``mk.rig_frames`` frames; ``mk.functional``
    tells which test). ``local_of[n]`` is pair n's observation in its marker's segment frame.
    A marker that moves takes its offset in the new bone's frame, and
    ``seen`` (confirmed markers seen lately, per segment) follows; ``moved[n]`` says which
    moved. ``sk``, ``mk`` and ``cfg`` are the :class:`~tracker.body.model.KernelSkeleton`,
    :class:`~tracker.tracking.records.MarkerState` and
    :class:`~tracker.tracking.records.KernelSettings`.

    A neighbour with no marker seen lately (``seen``) is not tracked, so its frame tells
    nothing; a marker rigid in it keeps its distance to the joint the two bones share,
    though, while it turns in s's frame (a functional test, as for joint centres). That
    neighbour is tried first, across the joint nearer the marker, and the marker takes its
    position in that bone's frame as it is; the skin pull then brings the bone to it.
    A segment that carries no markers (its marker set says so) takes none.

    One call per frame with the loop inside: a compiled call costs about 15 ns for every
    array it is handed (reference counts), and a call per marker with these records cost a
    quarter of a frame."""
    parent, body, bones, widths = sk.parent, sk.body, sk.bones, sk.widths
    mk_seg, mk_off, mk_anchor, mk_alt_n = mk.seg, mk.off, mk.anchor, mk.alt_n
    mk_nb, mk_nb_off, mk_nb_dist = mk.nb, mk.nb_off, mk.nb_dist
    rate, rigid_ratio, rigid_frames = cfg.offset_rate, cfg.rigid_ratio, cfg.rigid_frames
    tolerance = cfg.surface_tolerance
    there = np.empty(3)
    q = np.empty(3)
    for n in range(pair_obs.shape[0]):
        moved[n] = False
        k = pair_mk[n]
        if mk.state[k] != CONFIRMED:
            continue
        z = obs[pair_obs[n]]
        s = mk_seg[k]
        local = local_of[n]
        nb = mk_nb[k]
        if nb < 0:
            b = bones[s]
            ln2 = b[0] ** 2 + b[1] ** 2 + b[2] ** 2
            u = (local[0] * b[0] + local[1] * b[1] + local[2] * b[2]) / ln2
            best = 1e300
            for c in range(parent.shape[0]):  # an unseen bone across the nearer joint
                if (
                    seen[c] == 0
                    and sk.marker_limit[c] > 0
                    and body[c] != body[s]
                    and ((parent[c] == s and u >= 0.5) or (c == parent[s] and u < 0.5))
                ):
                    rho = joint_distance(z, s, c, parent, start)
                    bc = bones[c]
                    reach = np.sqrt(bc[0] ** 2 + bc[1] ** 2 + bc[2] ** 2) + widths[c]
                    if rho < reach and rho < best:
                        best, nb = rho, c
            if nb >= 0:
                mk_nb[k] = nb
                mk_nb_dist[k] = best
                mk.own_change[k] = mk.other_change[k] = 0.0
                mk.rig_frames[k] = 0
                mk.functional[k] = True
                continue
            for c in range(parent.shape[0]):  # the bone across the nearer joint that turns
                if (
                    (c == parent[s] or parent[c] == s)
                    and body[c] != body[s]
                    and sk.marker_limit[c] > 0
                ):
                    e = abs(closest_on_bone(z, start[c], end[c], q) - widths[c])
                    if e < best:
                        best, nb = e, c
            if nb < 0:
                continue
            mk_nb[k] = nb
            to_local(z, start[nb], rot[body[nb]], mk_nb_off[k])
            mk.own_change[k] = mk.other_change[k] = 0.0
            mk.rig_frames[k] = 0
            mk.functional[k] = False
            continue
        own = 0.0
        other = 0.0
        for x in range(3):
            own += (local[x] - mk_off[k, x]) ** 2
        functional = mk.functional[k]
        if functional and seen[nb] > 0:  # another marker holds it now: test in its frame
            mk_nb[k] = -1
            continue
        if functional:
            rho = joint_distance(z, s, nb, parent, start)
            other = (rho - mk_nb_dist[k]) ** 2
            mk_nb_dist[k] += rate * (rho - mk_nb_dist[k])
        else:
            to_local(z, start[nb], rot[body[nb]], there)
            for x in range(3):
                other += (there[x] - mk_nb_off[k, x]) ** 2
                mk_nb_off[k, x] += rate * (there[x] - mk_nb_off[k, x])
        w = 1.0 / rigid_frames
        mk.own_change[k] += w * (own - mk.own_change[k])
        mk.other_change[k] += w * (other - mk.other_change[k])
        mk.rig_frames[k] += 1
        floor, ratio = cfg.rigid_floor, rigid_ratio
        if functional:
            floor, ratio = cfg.functional_floor, cfg.functional_ratio
        if not (
            mk.rig_frames[k] >= rigid_frames
            and mk.own_change[k] > floor**2
            and mk.other_change[k] < ratio * mk.own_change[k]
        ):
            continue
        if functional:
            to_local(z, start[nb], rot[body[nb]], mk_nb_off[k])
        elif abs(closest_on_bone(z, start[nb], end[nb], q) - widths[nb]) >= tolerance:
            continue  # it must lie on that bone's cylinder as well
        seen[s] -= 1
        seen[nb] += 1
        mk_seg[k] = nb
        mk_nb[k] = -1
        for x in range(3):
            mk_off[k, x] = mk_nb_off[k, x]
            mk_anchor[k, x] = mk_nb_off[k, x]
        mk_alt_n[k] = 0
        moved[n] = True


@njit(cache=True)
def adopt_true_markers(t, obs, obs_labels, label_segment, sk, mk, buf):
    """The oracle's new markers: every observation of a true marker not yet in use becomes
    that marker (slot = true marker index), confirmed, on its true segment, with its offset
    in that segment's frame at the pose just solved."""
    start, rot, body = buf.start, buf.rot, sk.body
    local = np.empty(3)
    for i in range(obs.shape[0]):
        m = obs_labels[i]
        if m < 0 or m >= mk.seg.shape[0] or mk.seg[m] >= 0:
            continue
        s = label_segment[m]
        mk.seg[m] = s
        mk.state[m] = CONFIRMED
        mk.hits[m] = 1
        mk.last[m] = t
        to_local(obs[i], start[s], rot[body[s]], local)
        on_skin(local, sk.bones[s], sk.widths[s], 1.0, mk.off[m])
        mk.anchor[m] = mk.off[m]
        mk.ids[m] = m


@njit(cache=True)
def update_markers(t, obs, dist, pair_obs, pair_mk, sk, mk, cfg, buf):
    """After the solve of frame t: offsets follow the skin, a marker moves to another
    segment when that one keeps fitting it better or to the bone across its nearer joint
    when it moves with that one (Schubert et al. 2015), markers never
    confirmed are dropped, and points that lie on a cylinder surface, clear of every
    labeled point, become new (tentative) markers with public ids from ``mk.next_id``.
    ``buf`` is the frame's :class:`~tracker.tracking.records.Buffers` (its pose after the
    solve; ``pred`` is overwritten), ``dist`` the observations' distances to the bones there
    (:func:`~tracker.kernels.geometry.bone_distances`). With ``cfg.oracle`` the segments
    are the true ones: offsets follow the skin, and nothing else changes here
    (:func:`adopt_true_markers`)."""
    body, bones, widths, seg_limit = sk.body, sk.bones, sk.widths, sk.marker_limit
    start, end, rot, pred = buf.start, buf.end, buf.rot, buf.pred
    mk_seg, mk_off, mk_state, mk_hits, mk_last = mk.seg, mk.off, mk.state, mk.hits, mk.last
    mk_alt, mk_alt_n, mk_id, mk_anchor, mk_nb = mk.alt, mk.alt_n, mk.ids, mk.anchor, mk.nb
    n_ids, recycle_after = mk.next_id[0], cfg.recycle
    offset_rate, skin_pull, confirm_hits = cfg.offset_rate, cfg.skin_pull, cfg.confirm_hits
    switch_margin, switch_frames, max_slide = cfg.switch_margin, cfg.switch_frames, cfg.max_slide
    surface_tolerance, clearance = cfg.surface_tolerance, cfg.clearance
    local = np.empty(3)
    seen = np.zeros(start.shape[0], dtype=np.int64)  # confirmed markers seen lately
    for k in range(mk_state.shape[0]):
        if mk_state[k] == CONFIRMED and mk_last[k] > t - recycle_after:
            seen[mk_seg[k]] += 1
    local_of = np.empty((pair_obs.shape[0], 3))  # each pair's point in its segment's frame
    for n in range(pair_obs.shape[0]):
        s = mk_seg[pair_mk[n]]
        to_local(obs[pair_obs[n]], start[s], rot[body[s]], local_of[n])
    moved = np.zeros(pair_obs.shape[0], dtype=np.bool_)
    if not cfg.oracle:
        neighbour_moves(obs, pair_obs, pair_mk, local_of, sk, mk, seen, start, end, rot, cfg,
                        moved)  # fmt: skip
    for n in range(pair_obs.shape[0]):
        i, k = pair_obs[n], pair_mk[n]
        s = mk_seg[k]
        z = obs[i]
        for x in range(3):  # a marker that moved takes its offset in the bone it moved to
            local[x] = mk_off[k, x] if moved[n] else local_of[n, x]
        rate = offset_rate if mk_state[k] == CONFIRMED else cfg.tentative_rate
        for x in range(3):
            local[x] = mk_off[k, x] + rate * (local[x] - mk_off[k, x])
        # skin slides, but only so far from where the marker was put on: a limb held in a
        # wrong pose cannot drag its markers' offsets along with it
        slide = 0.0
        for x in range(3):
            slide += (local[x] - mk_anchor[k, x]) ** 2
        if slide > max_slide * max_slide:
            f = max_slide / np.sqrt(slide)
            for x in range(3):
                local[x] = mk_anchor[k, x] + f * (local[x] - mk_anchor[k, x])
        on_skin(local, bones[s], widths[s], skin_pull, mk_off[k])
        mk_hits[k] += 1
        mk_last[k] = t
        if mk_state[k] == TENTATIVE and mk_hits[k] >= confirm_hits:
            mk_state[k] = CONFIRMED
        if cfg.oracle:
            continue
        best, err = nearest_marked_surface(dist[i], widths, seg_limit)
        own = abs(dist[i, s] - widths[s])
        if best != s and own - err > switch_margin:
            if mk_alt[k] == best:
                mk_alt_n[k] += 1
            else:
                mk_alt[k] = best
                mk_alt_n[k] = 1
            if mk_alt_n[k] >= switch_frames:
                mk_seg[k] = best
                mk_nb[k] = -1
                to_local(z, start[best], rot[body[best]], mk_off[k])
                mk_anchor[k] = mk_off[k]
                mk_alt_n[k] = 0
        elif mk_alt_n[k] > 0:
            mk_alt_n[k] -= 1
    for k in range(mk_state.shape[0]):
        if mk_state[k] == TENTATIVE and mk_last[k] < t - cfg.tentative_frames:
            mk_state[k] = FREE
            mk_seg[k] = -1
    if cfg.oracle:
        return

    taken = np.zeros(obs.shape[0], dtype=np.bool_)
    for n in range(pair_obs.shape[0]):
        taken[pair_obs[n]] = True
    marker_positions(start, rot, body, mk_seg, mk_off, pred)
    c2 = clearance * clearance
    made = np.zeros(obs.shape[0], dtype=np.bool_)
    for i in range(obs.shape[0]):
        if taken[i]:
            continue
        z = obs[i]
        clear = True
        for j in range(obs.shape[0]):
            if (taken[j] or made[j]) and j != i:
                d = (obs[j, 0] - z[0]) ** 2 + (obs[j, 1] - z[1]) ** 2 + (obs[j, 2] - z[2]) ** 2
                if d < c2:
                    clear = False
                    break
        if clear:
            for k in range(mk_seg.shape[0]):
                if mk_seg[k] >= 0:
                    d = (
                        (pred[k, 0] - z[0]) ** 2
                        + (pred[k, 1] - z[1]) ** 2
                        + (pred[k, 2] - z[2]) ** 2
                    )
                    if d < c2:
                        clear = False
                        break
        if not clear:
            continue
        s, err = nearest_marked_surface(dist[i], widths, seg_limit)
        if err > surface_tolerance:
            continue
        # a segment takes at most its limit of markers (counting markers seen lately: one
        # more than it carries, SkeletonArrays.marker_limit): the rest are reflections
        # and ghosts
        on_segment = 0
        for k in range(mk_seg.shape[0]):
            if mk_seg[k] == s and mk_last[k] > t - recycle_after:
                on_segment += 1
        if on_segment >= seg_limit[s]:
            continue
        slot = _free_slot(mk_state, mk_last, t, recycle_after)
        if slot < 0:
            break
        mk_seg[slot] = s
        mk_state[slot] = TENTATIVE
        mk_hits[slot] = 1
        mk_last[slot] = t
        to_local(z, start[s], rot[body[s]], local)
        on_skin(local, bones[s], widths[s], 1.0 if skin_pull > 0.0 else 0.0, mk_off[slot])
        mk_anchor[slot] = mk_off[slot]
        for x in range(3):
            pred[slot, x] = z[x]
        mk_alt[slot] = -1
        mk_alt_n[slot] = 0
        mk_nb[slot] = -1
        mk_id[slot] = n_ids
        n_ids += 1
        made[i] = True
    mk.next_id[0] = n_ids


@njit(cache=True)
def reattach_by_side(points, offsets, identities, roots, quats, t0, t1, sk, mk, min_seen,
                     share, rot, start, end):  # fmt: skip
    """Move each confirmed marker to the segment whose cylinder side
    (:func:`~tracker.kernels.geometry.nearest_marked_side`) its observations of frames
    t0 .. t1 - 1 lay nearest most often, in the poses tracked there (``roots``,
    ``quats``; ``identities`` per observation), when it was seen at least ``min_seen``
    times, that is another segment and it holds at least ``share`` of them. One frame
    hardly tells a marker beside a joint from one across it (a start fit attaches by the
    capsule, whose caps overlap at the joint); a second of tracked poses does. Its offset
    becomes its mean position in that segment's frame over those frames when another
    marker held the segment there for ``min_seen`` observations; otherwise that frame was
    never tracked (a bone whose markers all sat on the neighbour is held where the solve
    left it), a mean in it is meaningless, and the offset is the position in the last
    frame instead, as for a neighbour move: its distance to the joint is right, and the
    solve turns the bone to it. Returns how many moved."""
    ns, cap, n_ids = start.shape[0], mk.ids.shape[0], mk.next_id[0]
    slot = np.full(n_ids, -1, dtype=np.int64)
    for k in range(cap):
        if mk.state[k] == CONFIRMED and 0 <= mk.ids[k] < n_ids:
            slot[mk.ids[k]] = k
    votes = np.zeros((cap, ns), dtype=np.int64)
    local_sum = np.zeros((cap, ns, 3))
    last = np.zeros((cap, ns, 3))  # the latest position in each segment's frame
    held = np.zeros(ns, dtype=np.int64)  # observations of the markers on each segment
    local = np.empty(3)
    for t in range(t0, t1):
        if not (np.isfinite(roots[t, 0]) and np.isfinite(roots[t, 1]) and np.isfinite(roots[t, 2])):
            continue
        forward_kinematics(roots[t], quats[t], sk.parent, sk.body, sk.bones, rot, start, end)
        for i in range(offsets[t], offsets[t + 1]):
            m = identities[i]
            if m < 0 or m >= n_ids or slot[m] < 0:
                continue
            k = slot[m]
            s = nearest_marked_side(points[i], start, end, sk.widths, sk.marker_limit)
            votes[k, s] += 1
            held[mk.seg[k]] += 1
            to_local(points[i], start[s], rot[sk.body[s]], local)
            for x in range(3):
                local_sum[k, s, x] += local[x]
                last[k, s, x] = local[x]
    moved = 0
    for k in range(cap):
        n = 0
        w = 0
        for s in range(ns):
            n += votes[k, s]
            if votes[k, s] > votes[k, w]:
                w = s
        if n < min_seen or n == 0 or w == mk.seg[k] or votes[k, w] < share * n:
            continue
        mk.seg[k] = w
        for x in range(3):
            if held[w] >= min_seen:  # w's frame was tracked there
                mk.off[k, x] = local_sum[k, w, x] / votes[k, w]
            else:
                mk.off[k, x] = last[k, w, x]
            mk.anchor[k, x] = mk.off[k, x]
        mk.nb[k] = -1
        mk.alt_n[k] = 0
        moved += 1
    return moved
