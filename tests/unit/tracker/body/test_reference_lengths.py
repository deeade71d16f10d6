"""tracker.body.reference_lengths: bone lengths from labeled markers alone."""

from functools import cache

import numpy as np

from tracker.body.reference_lengths import (
    labeled_trajectories,
    reference_lengths,
    sphere_centre,
    subject_references,
    template_segment,
)


def test_sphere_centre_recovers_the_joint_centre_of_markers_on_two_spheres():
    rng = np.random.default_rng(0)
    centre = np.array([0.1, -0.2, 0.3])
    d = rng.normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    near, far = centre + 0.2 * d, centre + 0.4 * d + rng.normal(0.0, 0.001, (200, 3))
    near[::7] = np.nan  # a marker unseen now and then
    assert np.allclose(sphere_centre([near, far]), centre, atol=2e-3)


@cache
def _dense():
    from tracker.synthetic.simulate import simulate_recording

    return simulate_recording("male", 0, "default", 0, markerset="dense")


def test_references_of_a_simulated_dense_set_are_near_its_true_bones():
    rec = _dense()
    sk = rec.truth.skeleton()
    refs = reference_lengths(labeled_trajectories(rec))
    for r in refs:
        true = sk.lengths[template_segment(sk.template, r.bone, r.side)]
        # the simulator's joint markers sit 4 to 6% of a bone from its joint, on the skin
        assert abs(r.length - true) < 0.045, (r.name, r.length, true)


def test_a_missing_marker_leaves_its_bone_without_reference_and_says_which():
    traj = {k: v for k, v in labeled_trajectories(_dense()).items() if k != "LANK"}
    shank = next(r for r in reference_lengths(traj) if r.name == "L_shank")
    assert np.isnan(shank.length) and "LANK" in shank.why


def test_sides_that_disagree_give_the_subject_no_reference():
    traj = dict(labeled_trajectories(_dense()))
    traj["LANK"] = traj["LANK"] + np.array([0.0, 0.0, -0.08])  # the left ankle marker 8 cm low
    shank = subject_references(reference_lengths(traj))["shank"]
    assert np.isnan(shank.length) and "differ" in shank.why
    assert shank.left - shank.right > 0.05
