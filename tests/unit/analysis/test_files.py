"""Fig. 2 and the Table I/II files (analysis.fig2, analysis.table1, analysis.table2 through
analysis.files) written from small synthetic incumbent curves."""

import numpy as np

from analysis.curves import Curve
from analysis.fig2 import fig2_caption, plot_fig2
from analysis.stats import (
    mark_table,
)
from analysis.table1 import write_table1
from analysis.table2 import write_table2


# ----- files -------------------------------------------------------------------------------
def _study():
    rng = np.random.default_rng(0)
    out = {}
    for d, scale in (("sheep", 0.02), ("male", 0.01)):
        out[d] = {}
        for o, rate in (("smac", 1.0), ("tpe", 0.6), ("random", 0.2)):
            runs = []
            for k in range(4):
                spent = np.sort(rng.uniform(50, 6e4, 12))
                spent[0] = 40 + 10 * k
                loss = scale * np.exp(-rate * np.arange(12) / 4) * (1 + 0.1 * rng.random())
                runs.append(Curve(d, o, k, spent, loss, 6e4 + 100 * k))
            out[d][o] = runs
    return out


def test_every_figure_and_table_file_is_written_and_not_empty(tmp_path):
    study = _study()
    refs = {
        "sheep": {"ground truth": 0.006, "manual guess": 0.016},
        "male": {"ground truth": 0.003},
    }
    paths = plot_fig2(study, refs, tmp_path / "fig2")
    assert [p.name for p in paths] == ["fig2.png", "fig2.pdf"]
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert paths[1].read_bytes()[:5] == b"%PDF-"
    assert "4 runs" in fig2_caption(study)

    final = {d: {o: [c.final for c in cs] for o, cs in by.items()} for d, by in study.items()}
    paths += write_table1(mark_table(final), tmp_path)
    rows = {"sheep": {"eq3": {"mean": 9.81, "std": 4.45, "max": 18.86}}, "male": {}}
    paths += write_table2(rows, tmp_path)
    names = [p.name for p in paths[2:]]
    assert names == [f"table{i}.{e}" for i in (1, 2) for e in ("md", "tex", "csv")]
    for p in paths:
        assert p.exists() and p.stat().st_size > 0, p
    assert "| sheep | 9.81 | 4.45 | 18.86 | - | - | - |" in (tmp_path / "table2.md").read_text()
