"""runner.objective: what a loss was computed with."""

import shutil

from runner.objective import objective_identity, recordings_folder
from runner.study import RunSpec
from tracker.synthetic.simulate import simulate_dataset


def test_the_identity_changes_with_the_contents_of_a_recording(tmp_path):
    spec = RunSpec(study="s", set_name="tiny", optimizer="random", seed_index=0, seed=0,
                   budget=1.0, dataset="tiny", profile="small")  # fmt: skip
    first, second = simulate_dataset("tiny", recordings_folder(tmp_path, "small", 0), "small")
    before = objective_identity(spec, tmp_path)
    shutil.copyfile(second, first)  # same name, other frames
    assert objective_identity(spec, tmp_path)["recordings"] != before["recordings"]
