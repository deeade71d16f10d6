"""Write a tracking result for other tools: labeled markers as C3D, skeleton motion as BVH.

C3D markers are named by segment (``l_shank_2``): a marker id is given the segment whose
muscle cylinder its observations lie closest to most often in the tracked poses (a marker
may switch segments while tracked, so this is a majority, computed here rather than kept
by the tracker).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from tracker.body.template import Skeleton
from tracker.io.recording import Recording
from tracker.tracking.evaluate import joint_positions

__all__ = [
    "bvh_parents",
    "marker_names",
    "marker_segments",
    "side_votes",
    "write_bvh",
    "write_labeled_c3d",
]

MM = 1000.0  # C3D points are written in millimetres
CM = 100.0  # BVH offsets and positions are written in centimetres
ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
JOINT_CHANNELS = ("Zrotation", "Xrotation", "Yrotation")


def marker_segments(recording: Recording, result, skeleton: Skeleton) -> dict[int, int]:
    """Segment index of every marker id that labels an observation: the segment whose
    cylinder side is closest to the id's observations most often, in the tracked pose of
    each frame (:func:`tracker.kernels.geometry.nearest_side`). By the capsule distance the tracker
    attaches with, markers near a joint were often named for the bone across it (README,
    "Commands", on ``--out labeled.c3d``)."""
    votes = side_votes(recording, result, skeleton, result.identities)
    return {i: int(v.argmax()) for i, v in enumerate(votes) if v.any()}


def side_votes(
    recording: Recording, result, skeleton: Skeleton, keys: np.ndarray, n_keys: int | None = None
) -> np.ndarray:
    """(n_keys, n_segments), by default n_keys = max key + 1: for each key (one per
    observation, -1: none), how many of
    its observations lie on each segment's cylinder side in the tracked pose of their frame
    (:func:`tracker.kernels.geometry.nearest_side`), over the tracked frames."""
    from tracker.body.model import SkeletonArrays
    from tracker.kernels.geometry import nearest_side
    from tracker.kernels.kinematics import forward_kinematics

    arr = SkeletonArrays.from_skeleton(skeleton)
    ns, nb = arr.n_segments, arr.n_bodies
    rot, start, end = np.empty((nb, 3, 3)), np.empty((ns, 3)), np.empty((ns, 3))
    n_keys = int(keys.max(initial=-1)) + 1 if n_keys is None else n_keys
    votes = np.zeros((n_keys, ns), dtype=np.int64)
    for t in range(result.start_frame, recording.n_frames):
        lo, hi = recording.offsets[t], recording.offsets[t + 1]
        here = np.flatnonzero(keys[lo:hi] >= 0)
        if len(here) == 0 or not np.all(np.isfinite(result.root[t])):
            continue
        forward_kinematics(result.root[t], result.quaternions[t], arr.parent, arr.body,
                           arr.bones, rot, start, end)  # fmt: skip
        for k in here:
            votes[keys[lo + k], nearest_side(recording.points[lo + k], start, end, arr.widths)] += 1
    return votes


def marker_names(recording: Recording, result, skeleton: Skeleton) -> dict[int, str]:
    """``<segment>_<k>`` for every marker id, k counting a segment's markers (from 1) in
    the order of their ids."""
    names, count = {}, {}
    seg_names = skeleton.template.segment_names
    for i, s in marker_segments(recording, result, skeleton).items():
        count[s] = count.get(s, 0) + 1
        names[i] = f"{seg_names[s]}_{count[s]}"
    return names


def write_labeled_c3d(recording: Recording, result, skeleton: Skeleton, path) -> Path:
    """Write every tracked marker id and every joint centre as a labeled C3D point, in mm.

    Points are named ``<segment>_<k>`` (:func:`marker_names`) for each id that labels at
    least one observation (the observation of that id in each frame), then ``joint_root``
    and ``joint_<segment>``
    (segment end joints from forward kinematics). A point without a value in a frame
    (marker not seen, frame before the tracked start) is written as the C3D standard's
    invalid point: coordinates zero and residual -1, which ezc3d reads back as NaN.
    """
    import ezc3d

    path = Path(path)
    n_t = recording.n_frames
    ids = result.identities
    marker_ids = np.unique(ids[ids >= 0])
    frame_of = np.repeat(np.arange(n_t), recording.counts())
    xyz = np.full((len(marker_ids), n_t, 3), np.nan)
    labeled = np.flatnonzero(ids >= 0)
    xyz[np.searchsorted(marker_ids, ids[labeled]), frame_of[labeled]] = recording.points[labeled]

    joints = np.full((n_t, skeleton.template.n_segments + 1, 3), np.nan)
    t0 = result.start_frame
    joints[t0:] = joint_positions(skeleton, result.root[t0:], result.quaternions[t0:])
    xyz = np.concatenate([xyz, joints.transpose(1, 0, 2)]) * MM  # (n_points, n_t, 3)
    names = marker_names(recording, result, skeleton)
    labels = [names[int(i)] for i in marker_ids]
    labels += ["joint_root", *(f"joint_{s}" for s in skeleton.template.segment_names)]

    missing = ~np.all(np.isfinite(xyz), axis=2)
    data = np.ones((4, len(labels), n_t))
    data[:3] = np.where(missing[..., None], 0.0, xyz).transpose(2, 0, 1)
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [float(recording.rate)]
    c["parameters"]["POINT"]["LABELS"]["value"] = labels
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c["data"]["points"] = data
    c["data"]["meta_points"] = {
        "residuals": np.where(missing, -1.0, 0.0)[None],
        "camera_masks": np.zeros((7, len(labels), n_t), dtype=bool),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    c.write(str(path))
    return path


def bvh_parents(skeleton: Skeleton) -> np.ndarray:
    """Parent of each segment in the BVH tree: the template's parent, except that root
    segments after the first hang under the first (BVH has one ROOT; they share its body)."""
    parent = skeleton.template.parent_index.copy()
    roots = np.flatnonzero(parent < 0)
    parent[roots[1:]] = roots[0]
    return parent


def write_bvh(result, skeleton: Skeleton, path, rate: float) -> Path:
    """Write the tracked motion as BVH, in centimetres and ZXY Euler degrees.

    Each segment is a joint at its start; its children (or its End Site) are offset by its
    bone vector (rest direction x length, cm), so joint positions match forward kinematics.
    The ROOT is the first root segment, with the root position and the root body's world
    rotation; further root segments are joints at offset zero with zero rotation (they
    share the root body). Every other joint rotates by its body's rotation relative to its
    parent's body. Frames run from ``result.start_frame`` on, at ``1 / rate`` s.
    """
    path = Path(path)
    tpl = skeleton.template
    parent = bvh_parents(skeleton)
    bones = tpl.directions * skeleton.lengths[:, None] * CM
    children = [np.flatnonzero(parent == s) for s in range(tpl.n_segments)]
    order: list[int] = []  # segments in the order their channels appear in MOTION

    def fmt(v) -> str:
        return " ".join(f"{x:.6f}" for x in v)

    def joint(s: int, depth: int) -> list[str]:
        pad = "\t" * depth
        order.append(s)
        head = "ROOT" if parent[s] < 0 else "JOINT"
        offset = bones[parent[s]] if tpl.parent_index[s] >= 0 else np.zeros(3)
        channels = ROOT_CHANNELS if parent[s] < 0 else JOINT_CHANNELS
        lines = [f"{pad}{head} {tpl.segment_names[s]}", f"{pad}{{"]
        lines += [f"{pad}\tOFFSET {fmt(offset)}"]
        lines += [f"{pad}\tCHANNELS {len(channels)} {' '.join(channels)}"]
        for c in children[s]:
            lines += joint(int(c), depth + 1)
        if not len(children[s]):
            lines += [f"{pad}\tEnd Site", f"{pad}\t{{", f"{pad}\t\tOFFSET {fmt(bones[s])}"]
            lines += [f"{pad}\t}}"]
        return [*lines, f"{pad}}}"]

    hierarchy = ["HIERARCHY", *joint(int(np.flatnonzero(parent < 0)[0]), 0)]

    t0 = result.start_frame
    quats = result.quaternions[t0:]
    n_f = len(quats)
    euler = np.zeros((n_f, tpl.n_segments, 3))
    body = tpl.body_of_segment
    own = [s for s in range(tpl.n_segments) if parent[s] < 0 or tpl.parent_index[s] >= 0]
    with warnings.catch_warnings():  # gimbal lock still gives angles that compose right
        warnings.simplefilter("ignore", UserWarning)
        for s in own:
            q = quats[:, body[s]][:, [1, 2, 3, 0]]  # ours w,x,y,z; scipy x,y,z,w
            euler[:, s] = Rotation.from_quat(q).as_euler("ZXY", degrees=True)
    values = np.concatenate([result.root[t0:] * CM, euler[:, order].reshape(n_f, -1)], axis=1)

    motion = ["MOTION", f"Frames: {n_f}", f"Frame Time: {1.0 / rate:.8f}"]
    motion += [fmt(row) for row in values]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(hierarchy + motion) + "\n")
    return path
