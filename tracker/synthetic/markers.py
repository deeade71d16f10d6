"""Skin markers of the synthetic recordings: placement on the muscle cylinders, and motion.

A marker sits on the cylinder of its bone (radius = muscle width, Eq. 6): at an axial
position along the bone and an angle around it, on the side cameras can see (not under
the belly, not on the inside of a leg). Over time it slides on the skin (soft-tissue
artifact), driven by the joint angles at both ends of its bone plus a slow random part,
and creeps towards the nearer joint (drift).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tracker.body.kinematics import forward_kinematics
from tracker.body.template import Skeleton, Template
from tracker.synthetic.datasets import Artifacts
from tracker.synthetic.motion import Motion, _smooth_noise

__all__ = ["MarkerLayout", "marker_trajectories", "place_markers", "segment_frames"]

STA_GAIN = 0.010  # m of skin sliding per rad of joint rotation (soft_tissue = 1)
STA_NOISE = 0.0015  # m, slow random part of the sliding
STA_MAX = 0.012  # m, the joint-driven sliding saturates here (skin stretches only so far)
MAX_DRIFT = 0.04  # m, drift never carries a marker further than this


@dataclass(frozen=True)
class MarkerLayout:
    """Where each marker sits: its segment, axial fraction along the bone, angle around it;
    ``cluster`` (M,) numbers the rigid plate a marker is on (-1: none)."""

    names: tuple[str, ...]
    segment: np.ndarray  # (M,) segment index
    axial: np.ndarray  # (M,) fraction of the bone length from its start joint
    angle: np.ndarray  # (M,) radians around the bone, in the segment's frame
    cluster: np.ndarray | None = None


def segment_frames(template: Template) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to each bone's rest direction (rest frame)."""
    d = template.directions
    up = np.array([0.0, 0.0, 1.0])
    e1 = np.cross(d, up)
    weak = np.linalg.norm(e1, axis=1) < 0.3
    e1[weak] = np.cross(d[weak], np.array([1.0, 0.0, 0.0]))
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(d, e1)
    return e1, e2


def _candidates(rng, segment, e1, e2):
    """400 candidate places on the segment's visible side (axial fraction, angle), and the
    side of the body (+1 left, -1 right, None) with every candidate's outward component."""
    cand_u = rng.uniform(0.15, 0.9, 400)
    cand_a = rng.uniform(-np.pi, np.pi, 400)
    normal = np.cos(cand_a)[:, None] * e1 + np.sin(cand_a)[:, None] * e2
    ok = normal[:, 2] > -0.35  # not underneath
    side = {"l": 1.0, "r": -1.0}.get(segment.name[:1]) if segment.name[1:2] == "_" else None
    outward = normal[:, 1] * side if side is not None else np.zeros(len(cand_a))
    return cand_u, cand_a, ok, side, outward


def _on_skin(u, a, segment):
    return np.stack([u * segment.length, segment.width * np.cos(a), segment.width * np.sin(a)], 1)


def _spread(pts, chosen, n, rng):
    """Farthest-point spread of ``n`` more picks: no two markers on top of each other."""
    if not chosen:
        chosen = [int(rng.integers(len(pts)))]
        n -= 1
    for _ in range(n):
        dmin = np.min(np.linalg.norm(pts[:, None] - pts[chosen][None], axis=2), axis=1)
        chosen.append(int(np.argmax(dmin)))
    return chosen


def place_markers(template: Template, rng: np.random.Generator, markerset=None) -> MarkerLayout:
    """Markers per the template's counts, spread out on the visible side of each cylinder;
    or per a :class:`~tracker.body.markerset.MarkerSet`: its names and counts, its placed
    markers at their axial fraction on their side (lateral, medial), its clusters as the
    corners of a plate. Without placements or clusters a set's segment is filled exactly
    as the template's counts fill it (same draws, same places)."""
    if markerset is not None:
        return _place_set(template, rng, markerset)
    e1, e2 = segment_frames(template)
    names, seg, axial, angle = [], [], [], []
    for s, segment in enumerate(template.segments):
        n = segment.markers
        if n == 0:
            continue
        cand_u, cand_a, ok, side, outward = _candidates(rng, segment, e1[s], e2[s])
        if side is not None:  # left/right segments: markers on the outer side
            ok &= outward > -0.2
        cand_u, cand_a = cand_u[ok], cand_a[ok]
        chosen = _spread(_on_skin(cand_u, cand_a, segment), [], n, rng)
        for k, c in enumerate(chosen):
            names.append(f"{segment.name}_{k + 1}")
            seg.append(s)
            axial.append(cand_u[c])
            angle.append(cand_a[c])
    return MarkerLayout(tuple(names), np.array(seg), np.array(axial), np.array(angle))


SIDE_COMPONENT = 0.5  # a placed lateral (medial) marker faces at least this far out (in)


def _place_set(template: Template, rng, mset) -> MarkerLayout:
    counts = mset.counts(template)  # checks the segment names
    e1, e2 = segment_frames(template)
    in_cluster = {m: c for c, cl in enumerate(mset.clusters) for m in cl.markers}
    where: dict[str, tuple[float, float]] = {}
    for s, segment in enumerate(template.segments):
        if counts[s] == 0:
            continue
        mine = mset.segments[segment.name]
        cand_u, cand_a, ok, side, outward = _candidates(rng, segment, e1[s], e2[s])
        free = [m for m in mine if m not in mset.placement and m not in in_cluster]
        base = ok & (outward > -0.2) if side is not None else ok
        chosen = _spread(_on_skin(cand_u[base], cand_a[base], segment), [], len(free), rng)
        for m, c in zip(free, chosen, strict=True) if free else ():
            where[m] = (cand_u[base][c], cand_a[base][c])
        for m in mine:
            if m in where or m in in_cluster:
                continue
            place = mset.placement[m]
            want = _side_mask(ok, outward, side, place.side)
            u = cand_u if place.axial is None else np.full(len(cand_u), place.axial)
            pts = _on_skin(u[want], cand_a[want], segment)
            done = [where[x] for x in mine if x in where]
            if done:
                have = _on_skin(*(np.array(v) for v in zip(*done, strict=True)), segment)
                c = int(np.argmax(np.min(np.linalg.norm(pts[:, None] - have[None], axis=2), 1)))
            else:
                c = int(rng.integers(len(pts)))
            where[m] = (u[want][c], cand_a[want][c])
        for cl in mset.clusters:
            if cl.segment != segment.name:
                continue
            want = _side_mask(ok, outward, side, cl.side)
            a0 = cand_a[want][int(rng.integers(int(want.sum())))]
            du, da = 0.5 * cl.size / segment.length, 0.5 * cl.size / segment.width
            corners = ((-1, -1), (1, -1), (1, 1), (-1, 1))
            for m, (i, j) in zip(cl.markers, corners, strict=False):
                where[m] = (cl.axial + i * du, a0 + j * da)
    names = mset.marker_names
    seg_of = mset.segment_of()
    index = {n: s for s, n in enumerate(template.segment_names)}
    return MarkerLayout(
        names,
        np.array([index[seg_of[m]] for m in names]),
        np.array([where[m][0] for m in names]),
        np.array([where[m][1] for m in names]),
        np.array([in_cluster.get(m, -1) for m in names]),
    )


def _side_mask(ok, outward, side, which: str) -> np.ndarray:
    """Candidates on ``which`` side of a left/right limb (all of ``ok`` elsewhere)."""
    if side is None or which == "any":
        return ok
    if which == "lateral":
        return ok & (outward > SIDE_COMPONENT)
    return ok & (outward < -SIDE_COMPONENT)


def _joint_angles(template: Template, quats: np.ndarray) -> np.ndarray:
    """(T, n_segments, 6): rotation vector of each segment's own joint and of its children."""
    n_t = quats.shape[0]
    rv = np.zeros((n_t, template.n_bodies, 3))
    rv[:, 1:] = (
        Rotation.from_quat(quats[:, 1:].reshape(-1, 4), scalar_first=True)
        .as_rotvec()
        .reshape(n_t, -1, 3)
    )
    body = template.body_of_segment
    out = np.zeros((n_t, template.n_segments, 6))
    for s in range(template.n_segments):
        if template.parent_index[s] >= 0:
            out[:, s, :3] = rv[:, body[s]]
        kids = np.flatnonzero(template.parent_index == s)
        if len(kids):
            out[:, s, 3:] = rv[:, body[kids]].mean(axis=1)
    return out


def marker_trajectories(
    skeleton: Skeleton,
    motion: Motion,
    layout: MarkerLayout,
    artifacts: Artifacts,
    rate: float,
    rng: np.random.Generator,
):
    """True marker positions and skin normals, (T, M, 3) each, in world coordinates."""
    tpl = skeleton.template
    n_t, n_m = motion.root.shape[0], len(layout.names)
    dt = 1.0 / rate
    seg = layout.segment
    length, width = skeleton.lengths[seg], skeleton.widths[seg]
    d = tpl.directions[seg]
    e1, e2 = (e[seg] for e in segment_frames(tpl))

    gain = rng.normal(0.0, STA_GAIN, (n_m, 2, 6)) * artifacts.soft_tissue
    theta = _joint_angles(tpl, motion.quaternions)[:, seg]  # (T, M, 6)
    # skin stretches only so far: the joint-driven part saturates smoothly at STA_MAX
    slide = STA_MAX * np.tanh(np.einsum("mkj,tmj->tmk", gain, theta) / STA_MAX)
    slide += _smooth_noise(rng, n_t, 2 * n_m, STA_NOISE, 0.4, dt).reshape(n_t, n_m, 2) * (
        artifacts.soft_tissue
    )
    toward = np.where(layout.axial < 0.5, -1.0, 1.0) * rng.uniform(0.3, 1.0, n_m)
    minutes = np.arange(n_t)[:, None] * dt / 60.0
    slide[:, :, 0] += np.clip(artifacts.drift * minutes * toward, -MAX_DRIFT, MAX_DRIFT)
    if layout.cluster is not None:  # a plate's markers slide over the skin together
        for c in np.unique(layout.cluster[layout.cluster >= 0]):
            members = np.flatnonzero(layout.cluster == c)
            slide[:, members] = slide[:, members[:1]]

    axial = np.clip(layout.axial * length + slide[:, :, 0], 0.02 * length, 0.98 * length)
    ang = layout.angle + slide[:, :, 1] / width
    normal_rest = np.cos(ang)[..., None] * e1 + np.sin(ang)[..., None] * e2
    local = axial[..., None] * d + width[None, :, None] * normal_rest

    bones = forward_kinematics(skeleton, motion.root, motion.quaternions)
    rot = bones.rotation[:, tpl.body_of_segment[seg]]  # (T, M, 3, 3)
    pos = bones.start[:, seg] + np.einsum("tmij,tmj->tmi", rot, local)
    normal = np.einsum("tmij,tmj->tmi", rot, normal_rest)
    return pos, normal, bones
