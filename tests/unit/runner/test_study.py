"""Study files: what they expand to, and the errors a wrong one gives."""

import pytest

from runner.study import StudyError, load_study, run_seed, study_from_dict
from tests.conftest import ROOT

STUDIES = ROOT / "studies"


def _raw(**top):
    base = {"budget": 100, "optimizers": ["random"], "sets": [{"benchmark": "branin"}]}
    return {**base, **top}


def test_the_smoke_study_runs_every_builtin_optimizer_on_tiny_with_two_seeds_and_smac_sets():
    from optimizers import available

    study = load_study(STUDIES / "smoke.toml")
    builtin = {n for n in available() if ":" not in n}
    main = [r for r in study.runs if r.set_name == "tiny"]
    assert {r.optimizer for r in main} == builtin
    assert {r.dataset for r in study.runs} == {"tiny"}
    assert len(main) == 2 * len(builtin)
    assert {r.set_name for r in study.runs} == {"tiny", "tiny-eq3", "tiny-start-00"}


def test_a_study_expands_to_sets_times_optimizers_times_seeds():
    sets = [{"benchmark": "branin"}, {"benchmark": "hartmann6"}]
    study = study_from_dict(_raw(seeds=3, optimizers=["random", "tpe"], sets=sets))
    assert len(study.runs) == 2 * 2 * 3
    assert len({r.path for r in study.runs}) == len(study.runs)
    assert str(study.runs[0].path) == "branin/random/0"


def test_run_seeds_derive_from_the_master_seed_and_the_index_only():
    a = study_from_dict(_raw(master_seed=1, seeds=3, optimizers=["random"]))
    b = study_from_dict(_raw(master_seed=1, seeds=5, optimizers=["tpe", "random"]))
    assert [r.seed for r in a.runs] == [run_seed(1, i) for i in range(3)]
    assert [r.seed for r in b.runs if r.optimizer == "random"][:3] == [r.seed for r in a.runs]
    assert len({run_seed(1, i) for i in range(10)}) == 10
    assert run_seed(2, 0) != run_seed(1, 0)


def test_per_recording_makes_one_set_per_recording():
    one = {"name": "start", "dataset": "sheep", "profile": "small", "per_recording": True,
           "start_frame": True}  # fmt: skip
    study = study_from_dict(_raw(seeds=1, sets=[one]))
    assert [(r.set_name, r.recording) for r in study.runs] == [
        ("start-00", "sheep_00"), ("start-01", "sheep_01")]  # fmt: skip
    assert all(r.start_frame for r in study.runs)


@pytest.mark.parametrize(
    "raw, message",
    [
        (_raw(budgets=3), "unknown keys \\['budgets'\\]"),
        (_raw(optimizers=["annealing"]), "unknown optimizer 'annealing'"),
        (_raw(sets=[{"dataset": "horse"}]), "unknown dataset 'horse'"),
        (_raw(sets=[{"benchmark": "rosenbrock"}]), "unknown benchmark 'rosenbrock'"),
        (_raw(budget=-5), "budget must be a positive number"),
        (_raw(seeds=2.5), "seeds must be a non-negative integer"),
        (_raw(sets=[{"dataset": "sheep", "start_frame": True}]), "needs per_recording"),
        (_raw(sets=[{"benchmark": "branin"}, {"benchmark": "branin"}]), "share the folder"),
        (_raw(sets=[]), "at least one \\[\\[sets\\]\\]"),
    ],
)
def test_a_wrong_study_is_refused_naming_the_key(raw, message):
    with pytest.raises(StudyError, match=message):
        study_from_dict(raw)


def test_a_broken_study_file_is_named_in_the_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x\n")
    with pytest.raises(StudyError, match="bad.toml: not valid TOML"):
        load_study(bad)
    with pytest.raises(StudyError, match="missing.toml: no such study file"):
        load_study(tmp_path / "missing.toml")


def test_your_own_recordings_need_a_template():
    raw = {"budget": 100, "optimizers": ["random"],
           "sets": [{"benchmark_options": {"recordings": ["a.c3d"]}}]}  # fmt: skip
    with pytest.raises(StudyError, match="needs benchmark_options.template"):
        study_from_dict(raw)


def test_the_log_scale_study_is_the_default_studys_eq4_sets_with_the_box_in_log():
    default = load_study(STUDIES / "default.toml")
    log = load_study(STUDIES / "log-scale.toml")

    def eq4(study):
        runs = [r for r in study.runs if r.objective == "eq4" and not r.start_frame]
        return [(r.dataset, r.profile, r.optimizer, r.seed, r.budget) for r in runs]

    assert eq4(log) == eq4(default)
    assert all(r.benchmark_options == {"log_scale": True} for r in log.runs)


def test_another_master_seed_gives_the_same_runs_with_other_seeds():
    default = load_study(STUDIES / "default.toml")
    other = load_study(STUDIES / "default.toml", master_seed=default.master_seed + 1)

    def without_seed(study):
        return [(r.dataset, r.profile, r.optimizer, r.budget, r.data_seed) for r in study.runs]

    assert without_seed(other) == without_seed(default)
    assert all(a.seed != b.seed for a, b in zip(default.runs, other.runs, strict=True))
