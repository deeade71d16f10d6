"""The bonebench commands end to end: simulate, track (with its exports), on small recordings."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bonebench.cli import main
from tracker.io.recording import load_recording, save_recording
from tracker.synthetic.simulate import simulate_recording


@pytest.fixture(scope="module")
def tiny():
    return simulate_recording("tiny", 0, seed=0)


def test_track_command_prints_one_json_object(tmp_path, tiny, capsys):
    path = save_recording(tiny, tmp_path / "tiny.npz")
    code = main(["track", "--template", "tiny", "--ground-truth", "--recording", str(path),
                 "--json", "--save", str(tmp_path / "res.npz")])  # fmt: skip
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["frames_tracked"] == tiny.n_frames and out["loss"] > 0
    assert (tmp_path / "res.npz").exists()


def test_track_command_with_wrong_parameter_names_names_them(tmp_path, tiny, capsys):
    path = save_recording(tiny, tmp_path / "tiny.npz")
    params = tmp_path / "p.json"
    params.write_text(json.dumps({"length_leg": 0.5}))
    code = main(["track", "--template", "tiny", "--params", str(params), "--recording", str(path)])
    assert code == 2
    assert "length_leg" in capsys.readouterr().err


def test_bonebench_track_writes_labeled_c3d_and_bvh(tmp_path, capsys):
    import json

    from bonebench.cli import main
    from tracker.io.recording import save_recording
    from tracker.synthetic.simulate import simulate_recording

    ezc3d = pytest.importorskip("ezc3d")
    take = tmp_path / "take.npz"
    save_recording(simulate_recording("tiny", 1, "small", 0), take)
    c3d, bvh = tmp_path / "labeled.c3d", tmp_path / "motion.bvh"
    args = ["track", "--template", "tiny", "--ground-truth", "--recording", str(take),
            "--out", str(c3d), "--out", str(bvh), "--json"]  # fmt: skip
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["written"] == [str(c3d), str(bvh)]
    assert "joint_root" in ezc3d.c3d(str(c3d))["parameters"]["POINT"]["LABELS"]["value"]
    assert bvh.read_text().startswith("HIERARCHY")
    assert main([*args[:-5], "--out", str(tmp_path / "x.fbx")]) == 2
    assert "x.fbx: --out writes .c3d" in capsys.readouterr().err


def test_view_command_draws_a_saved_result_with_its_template_file_and_bone_parameters(
    tmp_path, tiny, capsys
):
    import shutil

    from tracker.body.template import TEMPLATE_DIR, load_template

    take = save_recording(tiny, tmp_path / "take.npz")
    template = shutil.copy(TEMPLATE_DIR / "tiny.toml", tmp_path / "mine.toml")
    res = tmp_path / "res.npz"
    assert main(["track", "--template", str(template), "--recording", str(take),
                 "--save", str(res), "--json"]) == 0  # fmt: skip
    saved = json.loads(str(np.load(res)["summary"]))
    tpl = load_template("tiny")
    assert saved["parameters"] == tpl.parameter_dict(tpl.default_parameters())
    assert saved["template_path"] == str(template.resolve())
    capsys.readouterr()
    assert main(["view", str(res), "--out", str(tmp_path / "v.html"), "--max-frames", "50"]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "v.html")
    assert "Subsampled" in (tmp_path / "v.html").read_text()
    moved = take.rename(tmp_path / "moved.npz")
    assert main(["view", str(res)]) == 2
    assert f"{take}: no such recording file" in capsys.readouterr().err
    assert main(["view", str(res), "--recording", str(moved)]) == 0
    assert (tmp_path / "res.html").is_file()


def test_simulate_command_writes_the_dataset(tmp_path):
    assert main(["simulate", "--dataset", "tiny", "--out", str(tmp_path), "--quiet"]) == 0
    files = sorted((tmp_path / "tiny").glob("*.npz"))
    assert [f.name for f in files] == ["tiny_00.npz", "tiny_01.npz"]
    assert load_recording(files[0]).truth.template == "tiny"


def test_simulate_command_switches_artifacts_off(tmp_path):
    assert (
        main(["simulate", "--dataset", "tiny", "--out", str(tmp_path), "--quiet", "--no-ghosts"])
        == 0
    )
    rec = load_recording(tmp_path / "tiny" / "tiny_00.npz")
    assert np.all(rec.truth.labels >= 0)
    assert rec.meta["artifacts"]["ghosts"] == 0.0


def test_unknown_dataset_is_a_clear_error(tmp_path, capsys):
    assert main(["simulate", "--dataset", "cow", "--out", str(tmp_path)]) == 2
    assert "unknown dataset 'cow'" in capsys.readouterr().err


def test_bench_landscape_with_the_oracle_reports_both_landscapes(capsys):
    code = main(["bench", "landscape", "--body", "tiny", "--profile", "small", "--dirs", "1",
                 "--oracle", "--json"])  # fmt: skip
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["oracle"] is True
    tracker, oracle = out["tiny"], out["tiny"]["oracle"]
    for row in (tracker, oracle):
        assert set(row["worse_share"]) == {"0.02", "0.05", "0.1", "0.2"}
        assert len(row["points"]) == 1 + 4 + 5 * 10  # the truth, 1 direction per radius, cuts
        assert set(row["recordings"]) == {"tiny_00", "tiny_01"}
    # the same points, tracked twice: only the losses differ
    assert [p["joint_cm"] for p in tracker["points"]] == [p["joint_cm"] for p in oracle["points"]]
    assert tracker["points"][0]["terms"] != oracle["points"][0]["terms"]


def test_a_marker_set_derived_from_a_labeled_trial_tracks_a_take_of_that_set(tmp_path, capsys):
    """A lab's workflow: one labeled trial of its (dense) set -> a marker-set file ->
    tracking another take told that set."""
    trial = save_recording(simulate_recording("male", 0, "small", 0, markerset="dense"),
                           tmp_path / "trial.npz")  # fmt: skip
    take = save_recording(simulate_recording("male", 1, "small", 0, markerset="dense"),
                          tmp_path / "take.npz")  # fmt: skip
    out = tmp_path / "lab.toml"
    assert main(["markerset", "--from", str(trial), "--template", "human_male",
                 "--out", str(out)]) == 0  # fmt: skip
    assert "56 markers" in capsys.readouterr().out
    code = main(["track", "--template", "human_male", "--ground-truth", "--recording", str(take),
                 "--markerset", str(out), "--json"])  # fmt: skip
    assert code == 0
    assert json.loads(capsys.readouterr().out)["labeling_accuracy"] > 0.95


def test_simulate_all_with_a_human_marker_set_writes_the_humans_only(tmp_path):
    assert main(["simulate", "--profile", "small", "--markerset", "lowerbody", "--out",
                 str(tmp_path), "--quiet"]) == 0  # fmt: skip
    assert sorted(p.name for p in tmp_path.iterdir()) == ["female", "male"]
    rec = load_recording(tmp_path / "male" / "male_00.npz")
    assert rec.meta["markerset"] == "lowerbody" and len(rec.truth.marker_names) == 31


def test_a_bad_marker_set_file_is_one_message_naming_it(tmp_path, tiny, capsys):
    path = save_recording(tiny, tmp_path / "tiny.npz")
    bad = tmp_path / "bad.toml"
    bad.write_text('[segments]\nnot_a_segment = ["A"]\n')
    code = main(["track", "--template", "tiny", "--recording", str(path), "--markerset", str(bad)])
    assert code == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "not_a_segment" in err and len(err.strip().splitlines()) == 1
