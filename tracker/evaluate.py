"""Scores of a tracking result against the hidden ground truth of a recording."""

from __future__ import annotations

import numpy as np

from tracker.kinematics import forward_kinematics

__all__ = ["joint_positions", "labeling_accuracy", "truth_metrics"]


def labeling_accuracy(true_labels: np.ndarray, identities: np.ndarray) -> float:
    """Share of observations given the right identity. Each tracked marker id stands for the
    true marker it is most often seen on; an unlabeled ghost is right, a labeled one wrong."""
    if len(true_labels) == 0:
        return 1.0
    correct = (identities < 0) & (true_labels < 0)
    lab = identities >= 0
    if lab.any():
        ids, truth = identities[lab], true_labels[lab]
        n_true = int(max(truth.max(), 0)) + 2
        votes = np.zeros((int(ids.max()) + 1, n_true), dtype=np.int64)
        np.add.at(votes, (ids, truth + 1), 1)
        majority = votes.argmax(axis=1) - 1
        correct[lab] = (truth >= 0) & (majority[ids] == truth)
    return float(correct.mean())


def joint_positions(skeleton, root, quats) -> np.ndarray:
    """(T, n_segments + 1, 3): the root and every segment's end joint."""
    bones = forward_kinematics(skeleton, root, quats)
    return np.concatenate([root[:, None, :], bones.end], axis=1)


def truth_metrics(recording, skeleton, result) -> dict:
    truth = recording.truth
    t0 = result.start_frame
    first = recording.offsets[t0]
    out = {"labeling_accuracy": labeling_accuracy(truth.labels[first:], result.identities[first:])}
    true_skeleton = truth.skeleton()
    if true_skeleton is None or truth.root is None:
        return out
    tracked = slice(t0, recording.n_frames)
    est = joint_positions(skeleton, result.root[tracked], result.quaternions[tracked])
    ref = joint_positions(true_skeleton, truth.root[tracked], truth.quaternions[tracked])
    err = np.linalg.norm(est - ref, axis=2)
    root_err = err[:, 0]
    out.update(
        joint_error_m=float(err.mean()),
        root_error_m=float(np.median(root_err)),
        root_within_5cm=float(np.mean(root_err < 0.05)),
        frames_lost=int(np.sum(root_err > 0.2)),
    )
    return out
