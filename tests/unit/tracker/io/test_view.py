"""tracker.io.view: a saved tracking result as a self-contained HTML page that plays it in
3-D; what it embeds, bad input named, and (with Chromium) that a browser draws it."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest

from tracker.io.frame_view import frame_view
from tracker.io.recording import Recording, save_recording
from tracker.io.view import (
    STYLE,
    ViewError,
    check_page,
    find_chromium,
    identity_colours,
    read_result,
    render,
    write_frame_view,
    write_view,
)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """The tiny recording (3 s) tracked with its true skeleton, saved as bonebench track
    --save does: (folder, recording path, result path, recording, skeleton, result)."""
    from tracker.synthetic.simulate import simulate_recording
    from tracker.tracking.track import save_result, track

    folder = tmp_path_factory.mktemp("view")
    rec = simulate_recording("tiny", 0, "small", 0)
    skeleton = rec.truth.skeleton()
    result = track(rec, skeleton)
    rec_path = save_recording(rec, folder / "tiny.npz")
    tpl = skeleton.template
    summary = {"recording": str(rec_path), "template": tpl.name, **result.summary(),
               "parameters": tpl.parameter_dict(skeleton.parameters())}  # fmt: skip
    res_path = save_result(result, folder / "res.npz", summary)
    return folder, rec_path, res_path, rec, skeleton, result


def _data(page) -> dict:
    text = page.read_text()
    return json.loads(re.search(r'id="bonebench-data">(.*?)</script>', text, re.S).group(1))


@pytest.fixture(scope="module")
def page(saved):
    folder, _, res_path, *_ = saved
    return write_view(res_path, folder / "view.html")


def test_page_loads_nothing_from_the_network(page):
    text = page.read_text()
    assert "http://" not in text and "https://" not in text
    assert not re.search(r"<(script|img|link|iframe)[^>]*\b(src|href)=", text)
    assert "<canvas" in text


def test_page_embeds_every_frame_its_observations_identities_and_tracked_bones(saved, page):
    _, _, _, rec, skeleton, result = saved
    d = _data(page)
    assert d["frames"] == list(range(rec.n_frames)) and d["stride"] == 1
    assert d["counts"] == rec.counts().tolist()
    assert d["ids"] == result.identities.tolist()
    n_tracked = int(np.sum(np.all(np.isfinite(result.root), axis=1)))
    assert sum(d["tracked"]) == n_tracked
    assert len(d["bones"]) == n_tracked * skeleton.template.n_segments * 6
    assert len(d["colours"]) == result.identities.max() + 1
    assert "Subsampled" not in page.read_text()


def test_coordinates_are_embedded_in_whole_millimetres(saved, page):
    rec, skeleton = saved[3], saved[4]
    d = _data(page)
    assert d["points"] == np.rint(rec.points * 1000).astype(int).ravel().tolist()
    assert d["widths"] == np.rint(skeleton.widths * 1000).astype(int).tolist()


def test_a_long_recording_is_subsampled_to_max_frames_and_the_page_says_so(saved):
    folder, _, res_path, rec, _, _ = saved
    out = write_view(res_path, folder / "sub.html", max_frames=100)
    d = _data(out)
    stride = -(-rec.n_frames // 100)
    assert d["frames"] == list(range(0, rec.n_frames, stride)) and len(d["frames"]) <= 100
    t = d["frames"][3]
    first = sum(d["counts"][:3])
    shown = np.array(d["points"][3 * first : 3 * (first + d["counts"][3])]).reshape(-1, 3)
    assert np.array_equal(shown, np.rint(rec.frame(t) * 1000))
    assert f"every {stride}th frame is shown, {len(d['frames'])} of {rec.n_frames}" in (
        out.read_text()
    )


def test_a_moved_recording_is_named_and_found_with_the_recording_option(saved, tmp_path):
    _, rec_path, res_path, *_ = saved
    moved = tmp_path / "res.npz"
    shutil.copy(res_path, moved)
    summary = json.loads(str(np.load(moved)["summary"]))
    arrays = dict(np.load(moved))
    arrays["summary"] = np.str_(json.dumps({**summary, "recording": str(tmp_path / "gone.npz")}))
    np.savez(moved, **arrays)
    with pytest.raises(ViewError, match=r"gone\.npz: no such recording file.*--recording"):
        write_view(moved, tmp_path / "v.html")
    assert write_view(moved, tmp_path / "v.html", recording=rec_path).is_file()


def test_a_recording_of_another_length_is_refused_naming_it(saved, tmp_path):
    _, _, res_path, rec, _, _ = saved
    k = rec.n_frames // 2
    short = Recording(rec.points[: rec.offsets[k]], rec.offsets[: k + 1], rec.rate, name="short")
    path = save_recording(short, tmp_path / "short.npz")
    with pytest.raises(ViewError, match=rf"short\.npz: {k} frames .* tracked {rec.n_frames}"):
        write_view(res_path, tmp_path / "v.html", recording=path)


def test_a_missing_or_foreign_result_file_is_named(saved, tmp_path):
    _, rec_path, *_ = saved
    with pytest.raises(ViewError, match=r"nothing\.npz: no such result file"):
        read_result(tmp_path / "nothing.npz")
    with pytest.raises(ViewError, match=r"tiny\.npz: not a bonebench result"):
        read_result(rec_path)
    (tmp_path / "junk.npz").write_text("not a zip")
    with pytest.raises(ViewError, match=r"junk\.npz: not a readable bonebench result"):
        read_result(tmp_path / "junk.npz")


def test_a_result_saved_without_bone_parameters_is_refused(saved, tmp_path):
    _, _, res_path, *_ = saved
    arrays = dict(np.load(res_path))
    summary = json.loads(str(arrays["summary"]))
    del summary["parameters"]
    arrays["summary"] = np.str_(json.dumps(summary))
    np.savez(tmp_path / "old.npz", **arrays)
    with pytest.raises(ViewError, match=r"old\.npz: the result holds no bone parameters"):
        write_view(tmp_path / "old.npz", tmp_path / "v.html")


def test_identity_colours_are_distinct_and_none_is_the_unlabelled_grey():
    colours = identity_colours(80)
    assert len(set(colours)) == 80
    assert STYLE["unlabeled"] not in colours and STYLE["bone"] not in colours


def test_a_frame_view_page_shows_that_frame_with_its_identities(saved, tmp_path):
    _, _, _, rec, skeleton, result = saved
    t = rec.n_frames // 2
    d = _data(write_frame_view(frame_view(rec, result, t, skeleton), tmp_path / "f.html"))
    assert d["frames"] == [t] and d["tracked"] == [1]
    assert d["ids"] == result.identities[rec.offsets[t] : rec.offsets[t + 1]].tolist()
    assert len(d["bones"]) == skeleton.template.n_segments * 6


# ----- in a real browser ------------------------------------------------------------------
needs_chromium = pytest.mark.skipif(
    find_chromium() is None,
    reason="Chromium is not installed: apt-get install chromium (Debian) to run this test",
)


def _rgb(colour: str) -> np.ndarray:
    return np.array([int(colour[i : i + 2], 16) for i in (1, 3, 5)])


def _pixels_near(img: np.ndarray, colour: str, tol: int = 6) -> int:
    return int(np.sum(np.all(np.abs(img - _rgb(colour)) <= tol, axis=2)))


@needs_chromium
def test_chromium_draws_the_page_with_marker_bone_and_muscle_colours(saved, page, tmp_path):
    from PIL import Image

    _, _, _, rec, skeleton, result = saved
    drawn = render(page, tmp_path / "view.png", size=(1000, 700))
    img = np.asarray(Image.open(tmp_path / "view.png").convert("RGB")).astype(int)
    assert img.shape == (700, 1000, 3)
    d = _data(page)
    t = d["frames"][d["initial"]]
    assert drawn["drawn"] == str(t) and int(drawn["bones"]) == skeleton.template.n_segments
    assert int(drawn["markers"]) == rec.counts()[t]
    ids = result.identities[rec.offsets[t] : rec.offsets[t + 1]]
    colours = {d["colours"][i] for i in ids[ids >= 0]}
    seen = [c for c in colours if _pixels_near(img, c) >= 10]
    assert len(seen) >= len(colours) // 2, (sorted(colours), seen)  # some may hide others
    assert _pixels_near(img, STYLE["bone"]) > 100
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    muscle = (r - b > 15) & (r > g) & (g > b) & (r > 200)  # translucent orange on white
    assert muscle.sum() > 2000
    if np.any(ids < 0):
        assert _pixels_near(img, STYLE["unlabeled"]) >= 10


@needs_chromium
def test_a_page_whose_script_fails_is_reported_as_failed(page, tmp_path):
    broken = tmp_path / "broken.html"
    broken.write_text(page.read_text().replace('"widths":', '"no_widths":'))
    with pytest.raises(ViewError, match="broken.html: the page failed in Chromium"):
        check_page(broken)
