"""tracker.io.export: a tracked recording as labeled C3D and its motion as BVH read back right."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tracker.body.kinematics import forward_kinematics
from tracker.body.template import load_template
from tracker.io.export import (
    bvh_parents,
    marker_names,
    marker_segments,
    write_bvh,
    write_labeled_c3d,
)
from tracker.tracking.evaluate import joint_positions

ezc3d = pytest.importorskip("ezc3d")


@pytest.fixture(scope="module")
def tracked():
    from tracker.synthetic.simulate import simulate_recording
    from tracker.tracking.track import track

    rec = simulate_recording("tiny", 0, "small", 0)
    skeleton = rec.truth.skeleton()
    return rec, skeleton, track(rec, skeleton)


def _parse_bvh(text: str):
    """A small BVH reader: joints (name, parent, offset, channels), End Site offsets per
    joint, and the motion as a (frames, channels) array."""
    tokens = text.split()
    joints, ends, stack = [], {}, []
    i = tokens.index("HIERARCHY") + 1
    while tokens[i] != "MOTION":
        tok = tokens[i]
        if tok in ("ROOT", "JOINT"):
            parent = stack[-1] if stack else None
            assert (tok == "ROOT") == (parent is None)
            name = tokens[i + 1]
            assert tokens[i + 2] == "{" and tokens[i + 3] == "OFFSET"
            offset = np.array(tokens[i + 4 : i + 7], dtype=float)
            assert tokens[i + 7] == "CHANNELS"
            n = int(tokens[i + 8])
            joints.append((name, parent, offset, tokens[i + 9 : i + 9 + n]))
            stack.append(name)
            i += 9 + n
        elif tok == "End":
            assert tokens[i + 1 : i + 4] == ["Site", "{", "OFFSET"] and tokens[i + 7] == "}"
            ends[stack[-1]] = np.array(tokens[i + 4 : i + 7], dtype=float)
            i += 8
        elif tok == "}":
            stack.pop()
            i += 1
        else:
            raise AssertionError(f"unexpected token {tok!r}")
    assert not stack
    assert tokens[i + 1] == "Frames:" and tokens[i + 3 : i + 5] == ["Frame", "Time:"]
    n_frames, frame_time = int(tokens[i + 2]), float(tokens[i + 5])
    n_channels = sum(len(j[3]) for j in joints)
    lines = text.split("MOTION", 1)[1].strip().splitlines()[2:]
    assert len(lines) == n_frames
    assert all(len(line.split()) == n_channels for line in lines)
    motion = np.array([line.split() for line in lines], dtype=float)
    return joints, ends, motion, frame_time


def _bvh_positions(joints, ends, row):
    """World positions of every joint and End Site for one motion line (ZXY Euler)."""
    pos, rot, col = {}, {}, 0
    for name, parent, offset, channels in joints:
        values = row[col : col + len(channels)]
        col += len(channels)
        if parent is None:
            pos[name], local = offset + values[:3], values[3:]
            rot[name] = Rotation.from_euler("ZXY", local, degrees=True)
        else:
            pos[name] = pos[parent] + rot[parent].apply(offset)
            rot[name] = rot[parent] * Rotation.from_euler("ZXY", values, degrees=True)
    end = {n: pos[n] + rot[n].apply(off) for n, off in ends.items()}
    return pos, end


def _check_bvh(path, skeleton, root, quats, rate):
    tpl = skeleton.template
    joints, ends, motion, frame_time = _parse_bvh(path.read_text())
    names = [j[0] for j in joints]
    assert sorted(names) == sorted(tpl.segment_names)
    parent = bvh_parents(skeleton)
    for name, par, _, channels in joints:
        s = tpl.segment_index[name]
        assert par == (None if parent[s] < 0 else tpl.segment_names[parent[s]])
        assert len(channels) == (6 if par is None else 3)
        if tpl.parent_index[s] >= 0:  # true children keep the template's parent
            assert par == tpl.segment_names[tpl.parent_index[s]]
    leaves = {tpl.segment_names[s] for s in range(tpl.n_segments) if not np.any(parent == s)}
    assert set(ends) == leaves
    assert motion.shape[0] == len(root)
    assert frame_time == pytest.approx(1.0 / rate)

    bones = forward_kinematics(skeleton, root, quats)
    for k in range(0, len(root), max(1, len(root) // 7)):
        pos, end = _bvh_positions(joints, ends, motion[k])
        np.testing.assert_allclose(pos[names[0]], root[k] * 100.0, atol=1e-5)
        for name in names:
            s = tpl.segment_index[name]
            np.testing.assert_allclose(pos[name], bones.start[k, s] * 100.0, atol=1e-3)
        for name, p in end.items():
            np.testing.assert_allclose(p, bones.end[k, tpl.segment_index[name]] * 100.0, atol=1e-3)


def test_labeled_c3d_reads_back(tracked, tmp_path):
    rec, skeleton, result = tracked
    path = write_labeled_c3d(rec, result, skeleton, tmp_path / "labeled.c3d")
    c = ezc3d.c3d(str(path))
    labels = list(c["parameters"]["POINT"]["LABELS"]["value"])
    ids = np.unique(result.identities[result.identities >= 0])
    joints = ["joint_root", *(f"joint_{s}" for s in skeleton.template.segment_names)]
    names = marker_names(rec, result, skeleton)
    assert labels == [names[int(i)] for i in ids] + joints
    assert c["parameters"]["POINT"]["UNITS"]["value"][0].strip() == "mm"
    assert float(c["parameters"]["POINT"]["RATE"]["value"][0]) == rec.rate
    xyz = c["data"]["points"][:3]  # (3, n_points, n_frames), mm
    assert xyz.shape[2] == rec.n_frames

    # every observation of a marker is where that marker's point is in that frame
    frame_of = np.repeat(np.arange(rec.n_frames), rec.counts())
    for i in np.flatnonzero(result.identities >= 0)[::37]:
        k = labels.index(names[int(result.identities[i])])
        got = xyz[:, k, frame_of[i]]
        np.testing.assert_allclose(got, rec.points[i] * 1000.0, atol=1e-3)
    # a frame where a marker has no observation reads back as missing (NaN)
    seen = np.zeros((len(ids), rec.n_frames), dtype=bool)
    lab = result.identities >= 0
    seen[np.searchsorted(ids, result.identities[lab]), frame_of[lab]] = True
    assert not seen.all()
    assert np.all(np.isnan(xyz[:, : len(ids)][:, ~seen]))
    assert np.all(np.isfinite(xyz[:, : len(ids)][:, seen]))

    t0 = result.start_frame
    fk = joint_positions(skeleton, result.root[t0:], result.quaternions[t0:]) * 1000.0
    np.testing.assert_allclose(xyz[:, len(ids) :, t0:].transpose(2, 1, 0), fk, atol=1e-3, rtol=0)


def test_markers_are_named_by_the_segment_they_sit_on(tracked):
    rec, skeleton, result = tracked
    segments = marker_segments(rec, result, skeleton)
    names = marker_names(rec, result, skeleton)
    seg_names = skeleton.template.segment_names
    right = on_markers = 0
    for i, s in segments.items():
        true = rec.truth.labels[result.identities == i]
        true = true[true >= 0]
        if len(true):  # (an id seen only on ghosts has no true segment)
            on_markers += 1
            right += rec.truth.marker_segment[np.bincount(true).argmax()] == s
        assert names[i].rsplit("_", 1)[0] == seg_names[s]
    assert on_markers >= 10 and right / on_markers >= 0.9
    assert len(set(names.values())) == len(names)  # one name per marker


def _right_by_side_and_by_capsule(rec, result):
    """Shares of the labeled observations (from the start frame on) whose marker the export
    names by the segment it truly sits on: named by side (``marker_segments``) and named by
    the capsule distance the tracker uses (each marker's most frequent best surface)."""
    from tracker.body.model import SkeletonArrays
    from tracker.kernels.geometry import best_surface

    skeleton = rec.truth.skeleton()
    by_side = marker_segments(rec, result, skeleton)
    arr = SkeletonArrays.from_skeleton(skeleton)
    votes = {}
    frames = np.repeat(np.arange(rec.n_frames), rec.counts())
    for t in range(result.start_frame, rec.n_frames):
        b = forward_kinematics(skeleton, result.root[t], result.quaternions[t])
        for k in range(rec.offsets[t], rec.offsets[t + 1]):
            if result.identities[k] >= 0:
                s, _ = best_surface(rec.points[k], b.start, b.end, arr.widths)
                votes.setdefault(int(result.identities[k]), []).append(s)
    by_capsule = {i: int(np.bincount(v).argmax()) for i, v in votes.items()}
    lab = (result.identities >= 0) & (rec.truth.labels >= 0) & (frames >= result.start_frame)
    true_segment = rec.truth.marker_segment[rec.truth.labels[lab]]
    ids = result.identities[lab]
    right_side = np.mean(true_segment == np.array([by_side[int(i)] for i in ids]))
    right_capsule = np.mean(true_segment == np.array([by_capsule[int(i)] for i in ids]))
    return right_side, right_capsule


# Over the 4 sheep default recordings of seed 0 (n = 4; ground truth tracked), measured
# with skeleton benchmark version 9: gains of naming by side over naming by capsule 0.052,
# 0.012, 0.025, 0.048 (mean 0.034; version 8, whose start attachments stayed wrong more
# often, gained 0.068 to 0.082). The bar: naming by side is better on every recording, and
# by at least 0.017 on average: half the gain, so a change that loses most of the side
# rule's advantage fails, while one that moves single recordings by a point does not.
# (Humans gain less: their markers sit less often next to a joint, so the claim is the
# sheep's.)
SIDE_GAIN_MEAN = 0.017


def test_sheep_markers_are_named_by_side_better_than_by_capsule(default_recording, tracked_default):
    """The sheep's markers near joints: the export's names are right for more labeled
    observations than naming by the capsule distance the tracker uses."""
    gains = {}
    for index in range(4):
        side, capsule = _right_by_side_and_by_capsule(
            default_recording("sheep", index), tracked_default("sheep", index)
        )
        gains[index] = side - capsule
    assert min(gains.values()) > 0, gains
    assert np.mean(list(gains.values())) >= SIDE_GAIN_MEAN, gains


def test_bvh_of_tracked_motion(tracked, tmp_path):
    rec, skeleton, result = tracked
    path = write_bvh(result, skeleton, tmp_path / "motion.bvh", rec.rate)
    t0 = result.start_frame
    _check_bvh(path, skeleton, result.root[t0:], result.quaternions[t0:], rec.rate)


def test_bvh_with_several_root_segments(tmp_path):
    """The sheep root is three bones with one orientation: BVH still has one ROOT."""
    skeleton = load_template("sheep").skeleton()
    tpl = skeleton.template
    assert len(tpl.root_segments) > 1
    rng = np.random.default_rng(0)
    n_t = 12
    quats = Rotation.from_rotvec(rng.normal(0, 0.6, (n_t * tpl.n_bodies, 3))).as_quat()
    quats = quats[:, [3, 0, 1, 2]].reshape(n_t, tpl.n_bodies, 4)
    root = rng.normal(0, 1, (n_t, 3))
    result = SimpleNamespace(root=root, quaternions=quats, start_frame=2)
    path = write_bvh(result, skeleton, tmp_path / "sheep.bvh", 50.0)
    _check_bvh(path, skeleton, root[2:], quats[2:], 50.0)
