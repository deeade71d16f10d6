"""analysis.look: the skeleton and tracked-frame pictures."""

from __future__ import annotations

import pytest

from analysis.look import draw_skeletons, draw_tracked_frame
from tracker.body.template import load_template

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_draw_skeletons_writes_nonempty_png(tmp_path):
    tpl = load_template("sheep")
    guess = tpl.skeleton(tpl.manual_guess_parameters())
    out = draw_skeletons(guess, tpl.skeleton(), tmp_path / "sk.png", ("first guess", "template"))
    assert out == tmp_path / "sk.png"
    data = out.read_bytes()
    assert data.startswith(PNG_SIGNATURE) and len(data) > 1000


def test_draw_skeletons_refuses_skeletons_of_different_templates(tmp_path):
    with pytest.raises(ValueError, match="different templates"):
        draw_skeletons(
            load_template("sheep").skeleton(), load_template("tiny").skeleton(), tmp_path / "x"
        )


def test_draw_tracked_frame_writes_nonempty_png(tracked, tmp_path):
    rec, true_sk, res_true, _, _ = tracked
    frame = rec.n_frames // 2
    out = draw_tracked_frame(rec, res_true, frame, tmp_path / "frame.png", skeleton=true_sk)
    data = out.read_bytes()
    assert data.startswith(PNG_SIGNATURE) and len(data) > 1000
