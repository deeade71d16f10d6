"""The trace file: appended whole lines, a torn last line tolerated, never rewritten."""

import math

import numpy as np
import pytest

from runner.trace import TraceWriter, deterministic_view, read_trace, repair_torn_tail


def test_records_written_are_read_back_with_numpy_values_made_plain(tmp_path):
    path = tmp_path / "trace.jsonl"
    with TraceWriter(path) as out:
        out.append({"trial": np.int64(0), "loss": np.float64(0.5), "x": [np.float32(1.5)]})
        out.append({"trial": 1, "loss": math.inf})
    assert read_trace(path) == [{"trial": 0, "loss": 0.5, "x": [1.5]},
                                {"trial": 1, "loss": None}]  # fmt: skip


def test_a_torn_last_line_is_ignored_with_a_warning(tmp_path):
    path = tmp_path / "trace.jsonl"
    path.write_bytes(b'{"trial":0}\n{"trial":1}\n{"tri')
    with pytest.warns(UserWarning, match="torn last line of 5 bytes"):
        assert read_trace(path) == [{"trial": 0}, {"trial": 1}]


def test_repair_moves_the_torn_bytes_aside_and_appending_goes_on(tmp_path):
    path = tmp_path / "trace.jsonl"
    path.write_bytes(b'{"trial":0}\n{"tri')
    assert repair_torn_tail(path) == 5
    assert (tmp_path / "trace.jsonl.torn").read_bytes() == b'{"tri\n'
    with TraceWriter(path) as out:
        out.append({"trial": 1})
    assert read_trace(path) == [{"trial": 0}, {"trial": 1}]
    assert repair_torn_tail(path) == 0


def test_a_damaged_line_inside_the_trace_is_an_error_not_skipped(tmp_path):
    path = tmp_path / "trace.jsonl"
    path.write_bytes(b'{"trial":0}\nnot json\n{"trial":2}\n')
    with pytest.raises(ValueError, match="line 2 is not JSON"):
        read_trace(path)


def test_the_deterministic_view_drops_every_time_at_any_depth():
    rec = {"loss": 1.0, "ask_time": 0.1, "info": {"cpu_time": 2.0, "frames": 3,
           "instances": {"a": {"wall_time": 1.0, "loss": 1.0}}}}  # fmt: skip
    assert deterministic_view([rec]) == [
        {"loss": 1.0, "info": {"frames": 3, "instances": {"a": {"loss": 1.0}}}}
    ]
