"""experiments.baseline: another revision's tracker imported beside today's, and run in a
process of its own."""

import pytest

from experiments.baseline import BaselineProcess, baseline_track, rename_package


def test_every_reference_to_the_package_is_renamed_and_nothing_else():
    source = (
        "import tracker\n"
        "from tracker import kernels\n"
        "from tracker.kernels.cloud import fit_cloud\n"
        "x = tracker.body.model  # see :mod:`~tracker.tracking.track`\n"
        "tracker_settings = my_tracker.thing + experiments.tracker.x\n"
    )
    assert rename_package(source, "tracker", "tracker_abc") == (
        "import tracker_abc\n"
        "from tracker_abc import kernels\n"
        "from tracker_abc.kernels.cloud import fit_cloud\n"
        "x = tracker_abc.body.model  # see :mod:`~tracker_abc.tracking.track`\n"
        "tracker_settings = my_tracker.thing + experiments.tracker.x\n"
    )


def test_a_revision_s_tracker_imports_under_its_own_name(tmp_path):
    commit, track = baseline_track("HEAD", cache=tmp_path)
    assert track.__module__ == f"tracker_{commit}.tracking.track"
    sources = list((tmp_path / commit).rglob("*.py"))
    assert sources
    assert not any("from tracker." in p.read_text() for p in sources)


def test_an_unknown_revision_is_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match="no-such-revision"):
        baseline_track("no-such-revision", cache=tmp_path)


def test_the_baseline_process_tracks_as_that_revision_does(tmp_path):
    # HEAD's tracker is today's (the suite runs on a clean checkout): the same loss, timed
    # in the other process; its kernels compile there once (about a minute)
    from tracker.synthetic.simulate import simulate_recording
    from tracker.tracking.track import track

    rec = simulate_recording("sheep", 0, "small", seed=0)
    skeleton = rec.truth.skeleton()
    with BaselineProcess("HEAD", cache=tmp_path) as base:
        theirs = base(rec, skeleton)
    ours = track(rec, skeleton)
    assert theirs.loss == ours.loss
    assert theirs.frames_tracked == ours.frames_tracked
    assert theirs.cpu_time > 0
