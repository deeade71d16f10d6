"""tracker.io.draw and ``bonebench show``: one frame becomes a PNG; bad requests fail clearly."""

from __future__ import annotations

import numpy as np
import pytest

from bonebench.cli import main
from tracker.body.kinematics import forward_kinematics, identity_quaternions
from tracker.body.template import load_template
from tracker.io.draw import draw_frame
from tracker.io.recording import GroundTruth, Recording, save_recording

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _is_png(path) -> bool:
    data = path.read_bytes()
    return len(data) > 1000 and data.startswith(PNG_SIGNATURE)


@pytest.fixture
def tiny_recording():
    """Three frames of the 'tiny' body standing at 1 m, joints as markers plus one ghost."""
    tpl = load_template("tiny")
    sk = tpl.skeleton()
    n_frames = 3
    root = np.tile([0.0, 0.0, 1.0], (n_frames, 1))
    quats = identity_quaternions(tpl.n_bodies, n_frames)
    bones = forward_kinematics(sk, root, quats)
    ghost = [[0.5, 0.5, 0.3]]
    frames = [np.vstack([bones.end[t], ghost]) for t in range(n_frames)]
    labels = np.tile(np.r_[np.arange(tpl.n_segments), -1], n_frames)
    truth = GroundTruth(
        labels=labels,
        marker_names=tpl.segment_names,
        template="tiny",
        lengths=sk.lengths,
        widths=sk.widths,
        root=root,
        quaternions=quats,
    )
    return Recording.from_frames(frames, 100.0, name="tiny_test", truth=truth)


def test_draw_frame_with_skeleton_writes_png(tiny_recording, tmp_path):
    out = draw_frame(tiny_recording, frame=1, out=tmp_path / "tiny.png")
    assert out == tmp_path / "tiny.png"
    assert _is_png(out)


def test_draw_frame_without_truth_writes_png(tiny_recording, tmp_path):
    rec = Recording(tiny_recording.points, tiny_recording.offsets, 100.0, name="blind")
    assert _is_png(draw_frame(rec, frame=0, out=tmp_path / "blind.png"))


def test_draw_frame_defaults_to_middle_frame_in_current_directory(
    tiny_recording, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    out = draw_frame(tiny_recording)
    assert out == tmp_path / "tiny_test_frame1.png"
    assert _is_png(out)


def test_draw_frame_of_an_empty_frame_writes_png(tmp_path):
    rec = Recording.from_frames([np.zeros((0, 3))] * 2, 50.0, name="nothing")
    assert _is_png(draw_frame(rec, frame=0, out=tmp_path / "nothing.png"))


@pytest.mark.parametrize("frame", [3, -1])
def test_draw_frame_out_of_range_raises_value_error(tiny_recording, tmp_path, frame):
    with pytest.raises(ValueError, match=rf"frame {frame} .*0\.\.2"):
        draw_frame(tiny_recording, frame=frame, out=tmp_path / "never.png")
    assert not (tmp_path / "never.png").exists()


def test_cli_show_writes_png(tiny_recording, tmp_path, capsys):
    path = save_recording(tiny_recording, tmp_path / "tiny.npz")
    out = tmp_path / "x.png"
    assert main(["show", str(path), "--frame", "0", "--out", str(out)]) == 0
    assert _is_png(out)
    assert str(out) in capsys.readouterr().out


def test_cli_show_missing_recording_exits_2_naming_it(tmp_path, capsys):
    missing = tmp_path / "absent.npz"
    assert main(["show", str(missing), "--out", str(tmp_path / "x.png")]) == 2
    assert "absent.npz" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


def test_cli_show_frame_out_of_range_exits_2(tiny_recording, tmp_path, capsys):
    path = save_recording(tiny_recording, tmp_path / "tiny.npz")
    assert main(["show", str(path), "--frame", "9", "--out", str(tmp_path / "x.png")]) == 2
    assert "frame 9" in capsys.readouterr().err
