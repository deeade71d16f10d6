"""bonebench.cli: a command on a missing or empty input says so and exits 2."""


def test_bonebench_run_on_a_missing_study_says_so_and_exits_2(tmp_path, capsys):
    from bonebench.cli import main

    assert main(["run", str(tmp_path / "nope.toml"), "--quiet"]) == 2
    assert "nope.toml: no such study file" in capsys.readouterr().err


def test_bonebench_analyze_on_an_empty_folder_says_so_and_exits_2(tmp_path, capsys):
    from bonebench.cli import main

    assert main(["analyze", str(tmp_path), "--quiet"]) == 2
    assert "no runs with a trace" in capsys.readouterr().err
