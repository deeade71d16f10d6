"""The records the compiled kernels take: namedtuples of arrays and scalars, one meaning per
field. numba passes a namedtuple as one argument and reads its fields at no cost, so the
kernels (:mod:`tracker.kernels`) take a body's whole state rather than its arrays one by
one. The skeleton's record is :class:`tracker.body.model.KernelSkeleton`."""

from __future__ import annotations

from collections import namedtuple

import numpy as np

__all__ = [
    "Buffers",
    "CloudFit",
    "KernelSettings",
    "MarkerState",
    "Motion",
    "PoseSolve",
    "Frames",
    "RestartRule",
    "new_markers",
]

# Per marker slot (cap,): segment (-1: slot free), offset in the segment's frame (cap, 3),
# FREE / TENTATIVE / CONFIRMED, times seen, last frame seen, the segment that keeps fitting
# better and for how many frames, public id, offset when put on (cap, 3); the bone across
# the nearer joint it may move with (-1: none), its position in that bone's frame (cap, 3),
# its distance to their joint (for a bone no marker holds), the mean squared change of its
# position in its own and in that frame, the frames those cover, and whether the distance
# test (``functional``) or the frame test applies. ``next_id`` (1,): next public id.
MarkerState = namedtuple(
    "MarkerState",
    "seg off state hits last alt alt_n ids anchor nb nb_off nb_dist own_change other_change "
    "rig_frames functional next_id",
)

# The pose of a body and what the constant-velocity prediction needs: root (3,) and local
# quaternions (n_bodies, 4) now and one frame before, which bodies moved with a marker last
# frame, the last frame the limbs were pulled towards unlabeled points (1,), and per segment
# the last frame a labeled observation lay on its cylinder surface (n_seg,; COV).
Motion = namedtuple("Motion", "root quats prev_root prev_quats moving last_refit covered_at")

# Per-frame work arrays: world rotations (n_bodies, 3, 3), joints (n_seg, 3) at both ends of
# each bone, and marker predictions (cap, 3); ``clock`` counts the ticks spent in each phase
# of a frame (tracker.kernels.clock.PHASES, int64).
Buffers = namedtuple("Buffers", "rot start end pred clock")

# One Levenberg-Marquardt pose solve (tracker.kernels.pose): iterations, starting damping,
# Huber threshold (m), weight of l(C_t), weight and robust scale (m) of the unlabeled
# points' pull, largest root shift (m) and body turn (rad) per step, tries per iteration, and
# the damping's factor down after an accepted step and up after a rejected one.
PoseSolve = namedtuple(
    "PoseSolve",
    "n_iter damping huber limit_weight cloud_weight scale max_shift max_turn attempts "
    "damping_down damping_up",
)

# One start-frame fit into the cloud (tracker.kernels.cloud.fit_cloud and fit_rigid).
CloudFit = namedtuple("CloudFit", "limit_weight prior_weight n_iter damping scale max_step")

# What the per-frame kernels read of TrackerSettings (see tracker.tracking.settings), with
# times converted to frames (memory, recycle) and the two pose solves as PoseSolve records;
# ``oracle``: associate by the recording's true labels (tracker.tracking.track, oracle=True).
KernelSettings = namedtuple(
    "KernelSettings",
    "gate reacquire_gate reacquire_after min_pairs offset_rate tentative_rate skin_pull "
    "surface_tolerance clearance "
    "confirm_hits tentative_frames switch_margin switch_frames cy_cap refit_every refit_reach "
    "memory recycle max_slide rigid_ratio rigid_frames rigid_floor functional_floor "
    "functional_ratio fhat_cap oracle solve refit",
)


# When the frame loop hands back to Python to start again (tracker.kernels.frame.track_frames):
# frames without min_pairs pairs after which the body is lost, bad frames in a row after
# which a partly lost body starts again (frames; it grows after each such restart), the
# points a restart needs, the template's marker count, and the labeled share below which a
# frame is bad.
RestartRule = namedtuple("RestartRule", "lost_frames soft_frames enough n_template bad_share")

# The recording as the frame loop reads it: points (N, 3), the first row of every frame
# (T + 1,), rows that repeat a point of the same frame (N,), frames that hold such a row (T,);
# for the oracle (KernelSettings.oracle) the true marker of every row (N,; -1 none) and the
# segment of every true marker, else both empty.
Frames = namedtuple("Frames", "points offsets repeated has_repeat labels label_segment")


def new_markers(cap: int) -> MarkerState:
    """``cap`` free marker slots, public ids 0..cap-1."""
    return MarkerState(
        seg=np.full(cap, -1, dtype=np.int64),
        off=np.zeros((cap, 3)),
        state=np.zeros(cap, dtype=np.int64),
        hits=np.zeros(cap, dtype=np.int64),
        last=np.full(cap, -(10**9), dtype=np.int64),
        alt=np.full(cap, -1, dtype=np.int64),
        alt_n=np.zeros(cap, dtype=np.int64),
        ids=np.arange(cap, dtype=np.int64),
        anchor=np.zeros((cap, 3)),
        nb=np.full(cap, -1, dtype=np.int64),
        nb_off=np.zeros((cap, 3)),
        nb_dist=np.zeros(cap),
        own_change=np.zeros(cap),
        other_change=np.zeros(cap),
        rig_frames=np.zeros(cap, dtype=np.int64),
        functional=np.zeros(cap, dtype=np.bool_),
        next_id=np.array([cap], dtype=np.int64),
    )
