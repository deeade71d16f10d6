"""analysis.surrogate_compare.ranking_agreement: Table I's order on a surrogate study against
the real one's (the building itself: tests/integration/test_surrogate.py)."""

import pytest

from analysis.surrogate_compare import ranking_agreement

HEADER = "dataset,n_recordings,smac,tpe,random,gr.truth,n_runs_smac,n_runs_tpe,n_runs_random\n"


def _table(root, rows):
    (root / "report").mkdir(parents=True)
    (root / "report" / "table1.csv").write_text(HEADER + "".join(f"{r}\n" for r in rows))
    return root


def test_the_same_order_agrees_and_the_reverse_disagrees(tmp_path):
    real = _table(tmp_path / "real", ["sheep,3,0.01,0.02,0.03,0.005,10,10,10"])
    same = _table(tmp_path / "same", ["sheep,3,0.1,0.2,0.3,,10,10,10"])
    reverse = _table(tmp_path / "reverse", ["sheep,3,0.3,0.2,0.1,,10,10,10"])
    assert ranking_agreement(real, same)["sheep"]["kendall_tau"] == pytest.approx(1.0)
    row = ranking_agreement(real, reverse)["sheep"]
    assert row["kendall_tau"] == pytest.approx(-1.0)
    assert (row["best_real"], row["best_surrogate"], row["optimizers"]) == ("smac", "random", 3)


def test_a_study_without_its_table_is_named(tmp_path):
    real = _table(tmp_path / "real", ["sheep,3,0.01,0.02,0.03,0.005,10,10,10"])
    with pytest.raises(FileNotFoundError, match="none/report/table1.csv: no Table I"):
        ranking_agreement(real, tmp_path / "none")
