"""Scores of a tracking result against the hidden ground truth of a recording."""

from __future__ import annotations

import numpy as np

from tracker.body.kinematics import forward_kinematics
from tracker.kernels.geometry import best_surface

__all__ = [
    "COPY_TOL",
    "copy_pairs",
    "copy_unlabeled_share",
    "frames_without_loss",
    "ghost_unlabeled_share",
    "joint_positions",
    "labeled_share",
    "labeling_accuracy",
    "labeling_purity",
    "lost_frames",
    "physical_labels",
    "sides_right",
    "truth_metrics",
]


def labeling_accuracy(true_labels: np.ndarray, identities: np.ndarray) -> float:
    """Share of observations given the right identity. Each tracked marker id stands for the
    true marker it is most often seen on; an unlabeled ghost is right, a labeled one wrong."""
    if len(true_labels) == 0:
        return 1.0
    correct = (identities < 0) & (true_labels < 0)
    lab = identities >= 0
    if lab.any():
        ids, truth = identities[lab], true_labels[lab]
        correct[lab] = (truth >= 0) & (_majority(ids, truth)[ids] == truth)
    return float(correct.mean())


def _majority(ids: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Per tracked id (index), the true label it is seen on most often; every label < 0
    votes as one non-marker class, -1."""
    votes = np.zeros((int(ids.max()) + 1, int(max(truth.max(), 0)) + 2), dtype=np.int64)
    np.add.at(votes, (ids, np.maximum(truth, -1) + 1), 1)
    return votes.argmax(axis=1) - 1


def joint_positions(skeleton, root, quats) -> np.ndarray:
    """(T, n_segments + 1, 3): the root and every segment's end joint."""
    bones = forward_kinematics(skeleton, root, quats)
    return np.concatenate([root[:, None, :], bones.end], axis=1)


CHUNK_FRAMES = 2048  # joint positions are compared this many frames at a time


def truth_metrics(recording, skeleton, result) -> dict:
    """Labeling accuracy and, where the true poses are known, joint and root errors of the
    tracked frames. The joints are compared :data:`CHUNK_FRAMES` frames at a time, so that
    scoring a long recording needs no memory beyond the result's own size."""
    truth = recording.truth
    t0 = result.start_frame
    first = recording.offsets[t0]
    out = {"labeling_accuracy": labeling_accuracy(truth.labels[first:], result.identities[first:])}
    true_skeleton = truth.skeleton()
    if true_skeleton is None or truth.root is None:
        return out
    if true_skeleton.template.segment_names != skeleton.template.segment_names:
        return out  # another template's joints cannot be compared joint by joint
    root_err, err_sum = [], 0.0
    for a in range(t0, recording.n_frames, CHUNK_FRAMES):
        tracked = slice(a, min(a + CHUNK_FRAMES, recording.n_frames))
        est = joint_positions(skeleton, result.root[tracked], result.quaternions[tracked])
        ref = joint_positions(true_skeleton, truth.root[tracked], truth.quaternions[tracked])
        err = np.linalg.norm(est - ref, axis=2)
        err_sum += float(err.sum())
        root_err.append(err[:, 0])
    root_err = np.concatenate(root_err)
    out.update(
        joint_error_m=err_sum / (root_err.size * err.shape[1]),
        root_error_m=float(np.median(root_err)),
        root_within_5cm=float(np.mean(root_err < 0.05)),
        frames_lost=int(np.sum(root_err > 0.2)),
    )
    return out


# Scores for real recordings, where the true skeleton is unknown but the labels are.
# Any true label < 0 is a non-marker (-1: a ghost of the file or simulator, -2: a ghost
# added by tracker.synthetic.degrade). A non-marker observation lying within COPY_TOL of a true
# marker's observation in the same frame is an exact copy of that marker (the HDM05 file's
# *0, *1, *2): physically it IS that marker, and which of the two identical rows carries
# the label is arbitrary once a frame is shuffled.

COPY_TOL = 1e-9  # m


def copy_pairs(true_labels, points, offsets, tol: float = COPY_TOL):
    """(copy rows, original rows): each non-marker row lying on a marker row of its frame."""
    true_labels = np.asarray(true_labels)
    neg = np.flatnonzero(true_labels < 0)
    copies, originals = [np.zeros(0, dtype=np.int64)], [np.zeros(0, dtype=np.int64)]
    if len(neg) == 0:
        return copies[0], originals[0]
    frames, first = np.unique(np.searchsorted(offsets, neg, side="right") - 1, return_index=True)
    for t, cand in zip(frames, np.split(neg, first[1:]), strict=True):
        a, b = offsets[t], offsets[t + 1]
        mk = a + np.flatnonzero(true_labels[a:b] >= 0)
        if len(mk) == 0:
            continue
        d = np.abs(points[cand][:, None, :] - points[mk][None, :, :]).max(axis=2)
        hit = d.min(axis=1) <= tol
        copies.append(cand[hit])
        originals.append(mk[d[hit].argmin(axis=1)])
    return np.concatenate(copies).astype(np.int64), np.concatenate(originals).astype(np.int64)


def physical_labels(true_labels, points=None, offsets=None) -> np.ndarray:
    """True labels with each exact copy given the label of the marker it copies."""
    out = np.asarray(true_labels).copy()
    if points is not None and offsets is not None:
        copies, originals = copy_pairs(out, points, offsets)
        out[copies] = out[originals]
    return out


def labeling_purity(true_labels, identities, points=None, offsets=None) -> float:
    """Share of labeled observations (identity >= 0) whose true label is their identity's
    majority true label: 1.0 when every tracked marker stays on one true marker throughout.

    All non-markers vote as one class, and a labeled non-marker is impure (a ghost given an
    identity). With ``points`` and ``offsets``, exact copies count as the marker they copy
    (:func:`physical_labels`), so labeling the copy instead of its original is no error.
    NaN when nothing is labeled.
    """
    labels = physical_labels(true_labels, points, offsets)
    identities = np.asarray(identities)
    lab = identities >= 0
    if not lab.any():
        return float("nan")
    ids, truth = identities[lab], labels[lab]
    return float(np.mean((truth >= 0) & (_majority(ids, truth)[ids] == truth)))


def labeled_share(true_labels, identities, points=None, offsets=None) -> float:
    """Share of true-marker observations that got an identity (right or wrong).

    With ``points`` and ``offsets`` a marker and its exact copies are one physical
    observation, labeled when any of them is. NaN when there are no marker observations.
    """
    true_labels, identities = np.asarray(true_labels), np.asarray(identities)
    labeled = identities >= 0
    if points is not None and offsets is not None:
        copies, originals = copy_pairs(true_labels, points, offsets)
        labeled = labeled.copy()
        np.logical_or.at(labeled, originals, labeled[copies])
    marker = true_labels >= 0
    return float(labeled[marker].mean()) if marker.any() else float("nan")


def copy_unlabeled_share(true_labels, identities, points, offsets) -> float:
    """Share of (frame, copy) cases in which a marker and its exact copy got at most one
    identity between them, i.e. the copy did not become a second marker. NaN: no copies."""
    copies, originals = copy_pairs(true_labels, points, offsets)
    if len(copies) == 0:
        return float("nan")
    identities = np.asarray(identities)
    return float(np.mean(~((identities[copies] >= 0) & (identities[originals] >= 0))))


def ghost_unlabeled_share(true_labels, identities, label: int = -2) -> float:
    """Share of the observations whose true label is ``label`` (by default the ghosts added
    by :func:`tracker.synthetic.degrade.degrade`) left unlabeled. NaN when there are none."""
    rows = np.asarray(true_labels) == label
    return float(np.mean(np.asarray(identities)[rows] < 0)) if rows.any() else float("nan")


def lost_frames(result, max_unlabeled: float = 0.5, max_uncovered: float = 0.5) -> np.ndarray:
    """Per frame of ``result.frame_range``, True where the track counts as lost.

    On real data the true pose is unknown, so loss is read from the tracker's own per-frame
    terms: a frame is lost when more than ``max_unlabeled`` of its observations are
    unlabeled (UO; with a couple of ghosts among ~40 markers a held body labels ~90%), or
    when more than ``max_uncovered`` of the segments had no marker seen in the last second
    (COV). Frames before the start frame hold UO = COV = 1 and so count as lost; so do the
    frames before a restart, when they are lost by these rules (the tracker restarts after
    0.25 s with fewer than 80% of its markers labeled, or 10 frames with almost none).
    """
    uo, cov = np.asarray(result.terms["uo"]), np.asarray(result.terms["cov"])
    return (uo > max_unlabeled) | (cov > max_uncovered)


def frames_without_loss(result, max_unlabeled: float = 0.5, max_uncovered: float = 0.5) -> float:
    """Share of the scored frames not lost (:func:`lost_frames`); 1.0 for no frames."""
    lost = lost_frames(result, max_unlabeled, max_uncovered)
    return float(1.0 - lost.mean()) if lost.size else 1.0


def sides_right(recording, skeleton, result, n_frames: int = 50) -> float:
    """Share of sided markers that the tracked body holds on their own side: a body tracked
    facing backwards has its left and right swapped (round cylinders hardly tell front
    from back in one frame). At ``n_frames`` frames spread over the tracked range, every
    labeled observation of a marker named for a side (CMU and Plug-in Gait names: L or R,
    then a capital, e.g. ``LKNE``; or ``l_``/``r_`` as the simulator names them) that lies
    nearest a sided segment (``l_...``/``r_...``) counts; NaN when none does (another
    naming, or a body without sides)."""
    truth, names = recording.truth, recording.truth.marker_names
    sided = np.array([_side(n) for n in names] + [""])  # index -1: not a marker
    segs = skeleton.template.segment_names
    seg_side = np.array([n[0].upper() if n[:2] in ("l_", "r_") else "" for n in segs])
    tracked = np.flatnonzero(~np.isnan(result.root[:, 0]))
    if len(tracked) == 0 or not (sided != "").any():
        return float("nan")
    frames = tracked[np.linspace(0, len(tracked) - 1, min(n_frames, len(tracked))).astype(int)]
    bones = forward_kinematics(skeleton, result.root[frames], result.quaternions[frames])
    right = total = 0
    for k, t in enumerate(frames):
        a, b = recording.offsets[t], recording.offsets[t + 1]
        side = sided[truth.labels[a:b]]
        keep = side != ""
        if not keep.any():
            continue
        start, end = bones.start[k], bones.end[k]
        near = seg_side[[best_surface(z, start, end, skeleton.widths)[0]
                         for z in recording.points[a:b][keep]]]  # fmt: skip
        counted = near != ""
        right += int((near[counted] == side[keep][counted]).sum())
        total += int(counted.sum())
    return right / total if total else float("nan")


def _side(name: str) -> str:
    """'L' or 'R' for a marker named for a side (``LKNE``, ``subject:RASI``, or after its
    segment as the simulator and ``track --out`` name them, ``l_shank_2``), else ''."""
    n = name.split(":")[-1]
    if n[:2] in ("l_", "r_"):
        return n[0].upper()
    return n[0] if len(n) > 1 and n[0] in "LR" and n[1].isupper() else ""
