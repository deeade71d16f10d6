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
    """Where each marker sits: its segment, axial fraction along the bone, angle around it."""

    names: tuple[str, ...]
    segment: np.ndarray  # (M,) segment index
    axial: np.ndarray  # (M,) fraction of the bone length from its start joint
    angle: np.ndarray  # (M,) radians around the bone, in the segment's frame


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


def place_markers(template: Template, rng: np.random.Generator) -> MarkerLayout:
    """Markers per the template's counts, spread out on the visible side of each cylinder."""
    e1, e2 = segment_frames(template)
    names, seg, axial, angle = [], [], [], []
    for s, segment in enumerate(template.segments):
        n = segment.markers
        if n == 0:
            continue
        cand_u = rng.uniform(0.15, 0.9, 400)
        cand_a = rng.uniform(-np.pi, np.pi, 400)
        normal = np.cos(cand_a)[:, None] * e1[s] + np.sin(cand_a)[:, None] * e2[s]
        ok = normal[:, 2] > -0.35  # not underneath
        side = {"l": 1.0, "r": -1.0}.get(segment.name[:1]) if segment.name[1:2] == "_" else None
        if side is not None:  # left/right segments: markers on the outer side
            ok &= normal[:, 1] * side > -0.2
        cand_u, cand_a = cand_u[ok], cand_a[ok]
        pts = np.stack(
            [
                cand_u * segment.length,
                segment.width * np.cos(cand_a),
                segment.width * np.sin(cand_a),
            ],
            axis=1,
        )
        chosen = [int(rng.integers(len(pts)))]
        for _ in range(n - 1):  # farthest-point spread: no two markers on top of each other
            dmin = np.min(np.linalg.norm(pts[:, None] - pts[chosen][None], axis=2), axis=1)
            chosen.append(int(np.argmax(dmin)))
        for k, c in enumerate(chosen):
            names.append(f"{segment.name}_{k + 1}")
            seg.append(s)
            axial.append(cand_u[c])
            angle.append(cand_a[c])
    return MarkerLayout(tuple(names), np.array(seg), np.array(axial), np.array(angle))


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

    axial = np.clip(layout.axial * length + slide[:, :, 0], 0.02 * length, 0.98 * length)
    ang = layout.angle + slide[:, :, 1] / width
    normal_rest = np.cos(ang)[..., None] * e1 + np.sin(ang)[..., None] * e2
    local = axial[..., None] * d + width[None, :, None] * normal_rest

    bones = forward_kinematics(skeleton, motion.root, motion.quaternions)
    rot = bones.rotation[:, tpl.body_of_segment[seg]]  # (T, M, 3, 3)
    pos = bones.start[:, seg] + np.einsum("tmij,tmj->tmi", rot, local)
    normal = np.einsum("tmij,tmj->tmi", rot, normal_rest)
    return pos, normal, bones
