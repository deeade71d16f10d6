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


def test_viewer_still_writes_the_page_and_a_chromium_still_of_it(tracked, tmp_path):
    from analysis.look import viewer_still
    from tracker.io.frame_view import frame_view
    from tracker.io.view import find_chromium

    rec, true_sk, res_true, _, _ = tracked
    view = frame_view(rec, res_true, rec.n_frames // 2, true_sk)
    files, caption = viewer_still(view, tmp_path, "tiny", "best: smac seed 0")
    assert files[-1] == tmp_path / "viewer_tiny.html" and files[-1].stat().st_size > 0
    if find_chromium() is None:
        assert "apt-get install chromium" in caption
    else:
        assert files[0] == tmp_path / "viewer_tiny.png"
        assert files[0].read_bytes().startswith(PNG_SIGNATURE)
        assert "viewer_tiny.html" in caption and "best: smac seed 0" in caption


def test_viewer_still_without_chromium_says_how_to_get_it(tracked, tmp_path, monkeypatch):
    import tracker.io.view
    from analysis.look import viewer_still
    from tracker.io.frame_view import frame_view

    monkeypatch.setattr(tracker.io.view, "find_chromium", lambda: None)
    rec, true_sk, res_true, _, _ = tracked
    files, caption = viewer_still(frame_view(rec, res_true, 5, true_sk), tmp_path, "tiny")
    assert files == [tmp_path / "viewer_tiny.html"]
    assert caption.startswith("No still of the viewer page `viewer_tiny.html`")
    assert "apt-get install chromium" in caption
