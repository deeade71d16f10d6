"""tracker.synthetic.markers: marker sets put on the simulated subject."""

from functools import cache

import numpy as np

from tracker.body.markerset import load_markerset
from tracker.synthetic.markers import segment_frames
from tracker.synthetic.simulate import simulate_recording


@cache
def _recording(markerset, **kw):
    return simulate_recording("male", 0, "small", 0, markerset=markerset, **kw)


def test_the_standard_set_simulates_the_very_same_recording_as_no_set():
    a, b = _recording(None), _recording("standard")
    assert np.array_equal(a.points, b.points) and a.truth.marker_names == b.truth.marker_names


def test_a_set_puts_its_named_markers_on_their_segments():
    rec = _recording("dense")
    tpl = rec.truth.skeleton().template
    mset = load_markerset("dense", tpl)
    assert rec.truth.marker_names == mset.marker_names
    segment = [tpl.segment_names[s] for s in rec.truth.marker_segment]
    assert segment == [mset.segment_of()[m] for m in rec.truth.marker_names]
    assert rec.meta["markerset"] == "dense"


def test_the_motion_is_the_same_whatever_the_set():
    assert np.array_equal(_recording("dense").truth.root, _recording(None).truth.root)


def _local(rec, marker, frame=0):
    """The marker's true position in its segment's rest frame: along the bone, and the
    component towards the body's outside (+1 lateral)."""
    from tracker.body.kinematics import forward_kinematics

    truth, sk = rec.truth, rec.truth.skeleton()
    m = truth.marker_names.index(marker)
    s = truth.marker_segment[m]
    bones = forward_kinematics(
        sk, truth.root[frame : frame + 1], truth.quaternions[frame : frame + 1]
    )
    at = np.flatnonzero(truth.labels[rec.offsets[frame] : rec.offsets[frame + 1]] == m)
    z = rec.frame(frame)[at[0]]
    local = bones.rotation[0, sk.template.body_of_segment[s]].T @ (z - bones.start[0, s])
    e1, e2 = segment_frames(sk.template)
    side = 1.0 if sk.template.segment_names[s].startswith("l_") else -1.0
    radial = local - (local @ sk.template.directions[s]) * sk.template.directions[s]
    outward = radial / np.linalg.norm(radial)
    normal_y = (outward @ e1[s]) * e1[s][1] + (outward @ e2[s]) * e2[s][1]
    return (local @ sk.template.directions[s]) / sk.lengths[s], normal_y * side


def test_medial_and_lateral_knee_markers_sit_on_their_sides_at_the_knee():
    rec = _recording("dense", artifacts=_still())
    for marker, inside in (("LKNM", True), ("RKNM", True), ("LKNE", False), ("RKNE", False)):
        axial, outward = _local(rec, marker)
        assert abs(axial - 0.95) < 0.02, marker
        assert (outward < -0.4) if inside else (outward > 0.4), (marker, outward)


def _still():
    from tracker.synthetic.datasets import ARTIFACTS

    return ARTIFACTS.without("soft_tissue", "drift", "noise", "occlusion", "dropouts", "ghosts")


def test_a_clusters_markers_keep_their_distances_while_free_markers_slide():
    from tracker.synthetic.datasets import ARTIFACTS

    no_noise = ARTIFACTS.without("noise")

    def spread(markerset, a, b):  # std over time of the distance between two markers, seen
        rec = _recording(markerset, artifacts=no_noise)
        truth = rec.truth
        ia, ib = truth.marker_names.index(a), truth.marker_names.index(b)
        d = []
        for t in range(rec.n_frames):
            lab = truth.labels[rec.offsets[t] : rec.offsets[t + 1]]
            if ia in lab and ib in lab:
                pts = rec.frame(t)
                d.append(np.linalg.norm(pts[lab == ia][0] - pts[lab == ib][0]))
        return np.std(d)

    plate = spread("lowerbody", "LTH1", "LTH3")
    free = spread("dense", "LTHI", "LTHA")  # two free markers on the same thigh
    assert plate < 0.2 * free, (plate, free)
