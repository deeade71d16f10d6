"""bonebench fit: a template fitted to a user's own recordings through the runner; its
outputs, resuming, and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bonebench.cli import main
from runner.fit import FitError, fit
from tracker.body.template import load_template
from tracker.io.recording import save_recording
from tracker.synthetic.simulate import simulate_recording
from tracker.tracking.track import track

ezc3d = pytest.importorskip("ezc3d")
BUDGET = 16 * 800  # frames: about 16 evaluations of both tiny recordings


def _as_c3d(rec, path, units="mm", rate=None):
    """The recording as a labeled C3D file (one point per true marker, NaN when unseen)."""
    scale = {"mm": 1000.0, "cm": 100.0, "m": 1.0}[units]
    n_m = len(rec.truth.marker_names)
    xyz = np.full((n_m, rec.n_frames, 3), np.nan)
    frame_of = np.repeat(np.arange(rec.n_frames), rec.counts())
    real = rec.truth.labels >= 0
    xyz[rec.truth.labels[real], frame_of[real]] = rec.points[real] * scale
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [float(rate or rec.rate)]
    c["parameters"]["POINT"]["LABELS"]["value"] = list(rec.truth.marker_names)
    c["parameters"]["POINT"]["UNITS"]["value"] = [units]
    data = np.ones((4, n_m, rec.n_frames))
    data[:3] = xyz.transpose(2, 0, 1)
    c["data"]["points"] = data
    c.write(str(path))
    return path


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Two tiny recordings as files: one .npz, one C3D in cm."""
    d = tmp_path_factory.mktemp("own")
    a, b = (simulate_recording("tiny", i, "small", 0) for i in range(2))
    return [str(save_recording(a, d / "walk.npz")), str(_as_c3d(b, d / "turn.c3d", "cm"))]


@pytest.fixture(scope="module")
def fitted(files, tmp_path_factory):
    """A random-search fit of the tiny template, scaled 1.3 times too large first."""
    out = tmp_path_factory.mktemp("fit")
    outcome = fit("tiny", files, out, optimizer="random", budget_frames=BUDGET, seed=3,
                  scale=1.3, progress=False)  # fmt: skip
    return out, outcome


def _smac_fit_configs(files, out) -> tuple[dict, list[dict]]:
    """The start template's configuration, and every configuration a short SMAC fit tried."""
    from benchmarks import SkeletonBenchmark
    from runner.trace import read_trace

    fit("tiny", files, out, optimizer="smac", budget_frames=14 * 320, progress=False)
    bench = SkeletonBenchmark("own", recordings=[str(f) for f in files], template="tiny")
    start = dict(bench.configuration_space().get_default_configuration())
    return start, [r["config"] for r in read_trace(out / "runs/fit/smac/0/trace.jsonl")]


def test_fit_lowers_the_loss_of_a_wrongly_scaled_template(fitted):
    _, o = fitted
    assert o.status == "finished"
    assert set(o.fitted) == {"tiny_00", "turn"}
    assert o.fitted_loss < o.start_loss


def test_fit_writes_template_params_report_picture_and_trace(fitted):
    out, o = fitted
    for key in ("start_template", "fitted_template", "fitted_params", "report", "skeletons",
                "trace"):  # fmt: skip
        assert o.files[key].is_file(), key
    report = o.files["report"].read_text()
    assert "tiny_00" in report and "turn" in report and f"{o.fitted_loss:.5g}" in report
    trace = [json.loads(line) for line in o.files["trace"].read_text().splitlines()]
    assert sum(r["cost"] for r in trace) >= BUDGET


def test_fitted_template_is_a_template_whose_defaults_are_the_fit(fitted, files):
    out, o = fitted
    tpl = load_template(o.files["fitted_template"])
    params = json.loads(o.files["fitted_params"].read_text())
    np.testing.assert_allclose(tpl.default_parameters(), [params[n] for n in tpl.parameter_names])
    from tracker.io.recording import read_recording

    rec = read_recording(files[0])
    assert track(rec, tpl.skeleton()).loss == pytest.approx(o.fitted["tiny_00"]["loss"], rel=1e-12)


def test_start_template_is_the_scaled_template(fitted):
    _, o = fitted
    scaled = load_template(o.files["start_template"])
    np.testing.assert_allclose(
        scaled.default_parameters(), 1.3 * load_template("tiny").default_parameters()
    )


def test_the_same_fit_again_resumes_and_tracks_nothing_new(fitted, files):
    out, o = fitted
    before = o.files["trace"].read_text()
    again = fit("tiny", files, out, optimizer="random", budget_frames=BUDGET, seed=3,
                scale=1.3, progress=False)  # fmt: skip
    assert o.files["trace"].read_text() == before
    assert again.fitted_loss == o.fitted_loss


def test_a_larger_budget_continues_the_fit(files, tmp_path):
    fit("tiny", files, tmp_path, optimizer="random", budget_frames=3000, seed=1, progress=False)
    n = len((tmp_path / "runs/fit/random/0/trace.jsonl").read_text().splitlines())
    fit("tiny", files, tmp_path, optimizer="random", budget_frames=6000, seed=1, progress=False)
    lines = (tmp_path / "runs/fit/random/0/trace.jsonl").read_text().splitlines()
    assert len(lines) > n


def test_other_settings_in_the_same_folder_are_refused(fitted, files):
    out, _ = fitted
    with pytest.raises(FitError, match="other settings"):
        fit("tiny", files, out, optimizer="random", budget_frames=BUDGET, seed=3, scale=1.2,
            progress=False)  # fmt: skip


def test_auto_start_frame_is_optimized_per_recording(files, tmp_path):
    o = fit("tiny", files, tmp_path, optimizer="random", budget_frames=2500, seed=0,
            start_frame="auto", progress=False)  # fmt: skip
    assert set(o.start_frames) == {"tiny_00", "turn"}
    for name, frame in o.start_frames.items():
        assert o.config[f"start_frame:{name}"] == frame
        assert o.fitted[name]["start_frame"] == frame


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"height": 1.8, "scale": 1.1}, "not both"),
        ({"height": 18.0}, "--height 18.0"),
        ({"scale": -1.0}, "--scale -1.0"),
        ({"budget_frames": 0}, "must be positive"),
    ],
)
def test_bad_options_are_refused_before_anything_runs(files, tmp_path, kwargs, match):
    with pytest.raises(FitError, match=match):
        fit("tiny", files, tmp_path / "x", progress=False, **kwargs)
    assert not (tmp_path / "x" / "runs").exists()


def test_recordings_of_different_frame_rates_are_refused_naming_both(tmp_path):
    rec = simulate_recording("tiny", 0, "small", 0)
    a = _as_c3d(rec, tmp_path / "a.c3d", rate=100.0)
    b = _as_c3d(rec, tmp_path / "b.c3d", rate=120.0)
    with pytest.raises(FitError, match=r"a\.c3d at 100 Hz.*b\.c3d at 120 Hz"):
        fit("tiny", [a, b], tmp_path / "out", progress=False)


def test_recordings_in_different_units_fit_together(files, tmp_path):
    from tracker.io.recording import read_recording

    rec = simulate_recording("tiny", 1, "small", 0)
    mm = read_recording(_as_c3d(rec, tmp_path / "mm.c3d", "mm"))
    cm = read_recording(files[1])
    np.testing.assert_allclose(np.sort(mm.points, axis=0), np.sort(cm.points, axis=0), atol=1e-6)


def test_a_recording_with_every_frame_empty_is_refused_naming_it(tmp_path, files):
    rec = simulate_recording("tiny", 0, "small", 0)
    path = _as_c3d(rec, tmp_path / "empty.c3d")
    c = ezc3d.c3d(str(path))
    c["data"]["points"][:3] = np.nan
    c.write(str(path))
    with pytest.raises(FitError, match=r"empty\.c3d: no marker is observed"):
        fit("tiny", [files[0], path], tmp_path / "out", progress=False)


def test_a_missing_file_and_a_listed_twice_file_are_refused(files, tmp_path):
    with pytest.raises(FitError, match="nothere.c3d: no such recording"):
        fit("tiny", [tmp_path / "nothere.c3d"], tmp_path / "out", progress=False)
    with pytest.raises(FitError, match="listed twice"):
        fit("tiny", [files[0], files[0]], tmp_path / "out", progress=False)


def test_cli_fit_prints_losses_and_files_and_reports_errors(files, tmp_path, capsys):
    code = main(["fit", "--template", "tiny", "--recordings", *files, "--optimizer", "random",
                 "--budget-frames", "2000", "--out", str(tmp_path), "--quiet"])  # fmt: skip
    text = capsys.readouterr().out
    assert code == 0
    assert "mean loss:" in text and "fitted_template:" in text
    code = main(["fit", "--template", "nosuch", "--recordings", *files, "--out", str(tmp_path)])
    assert code == 2
    assert "nosuch: no such template" in capsys.readouterr().err


def test_an_animal_template_on_a_human_reports_its_own_poor_fit(tmp_path):
    rec = simulate_recording("male", 0, "small", 0)
    path = save_recording(rec, tmp_path / "human.npz")
    o = fit("sheep", [path], tmp_path / "out", optimizer="random",
            budget_frames=2 * rec.n_frames, progress=False)  # fmt: skip
    assert any("poor fit" in w and "does not match the subject" in w for w in o.warnings)
    assert "poor fit" in o.files["report"].read_text()
    human = track(rec, load_template("human_male").skeleton()).loss
    assert o.fitted_loss > 3 * human


def test_a_smac_fit_of_several_recordings_races_against_the_start_template(files, tmp_path):
    start, configs = _smac_fit_configs(files, tmp_path)
    assert start in configs


def test_a_smac_fit_of_one_recording_searches_without_the_start_template(files, tmp_path):
    start, configs = _smac_fit_configs(files[:1], tmp_path)
    assert start not in configs
