"""TrackerSettings: one table of allowed ranges, one message format."""

from dataclasses import fields

import pytest

from tracker.tracking.settings import RANGES, TrackerSettings, kernel_settings


def test_the_defaults_are_valid():
    TrackerSettings()


def test_every_setting_has_an_allowed_range():
    assert set(RANGES) == {f.name for f in fields(TrackerSettings)}


def test_a_value_outside_its_range_names_parameter_range_and_value():
    with pytest.raises(
        ValueError, match=r"^TrackerSettings: gate must be in \(0, inf\), got -0\.05$"
    ):
        TrackerSettings(gate=-0.05)


def test_an_open_end_excludes_the_end_itself():
    with pytest.raises(ValueError, match=r"^TrackerSettings: gate must be in \(0, inf\), got 0"):
        TrackerSettings(gate=0)


def test_a_closed_end_includes_it():
    assert TrackerSettings(skin_pull=1.0).skin_pull == 1.0
    with pytest.raises(ValueError, match=r"skin_pull must be in \[0, 1\], got 1\.5$"):
        TrackerSettings(skin_pull=1.5)


def test_a_count_must_be_an_integer():
    with pytest.raises(ValueError, match=r"n_iter must be in integers in \[0, inf\), got 2\.5$"):
        TrackerSettings(n_iter=2.5)


def test_a_non_number_is_refused():
    with pytest.raises(
        ValueError, match=r"^TrackerSettings: clearance must be in \[0, inf\), got '3'$"
    ):
        TrackerSettings(clearance="3")


def test_kernel_settings_turn_seconds_into_frames():
    k = kernel_settings(TrackerSettings(attach_memory=0.5, recycle_time=2.0), 100.0)
    assert (k.memory, k.recycle) == (50, 200)
    assert k.solve.cloud_weight == 0.0 and k.refit.scale == TrackerSettings().robust_scale


def test_windows_are_the_same_time_at_every_frame_rate():
    cfg = TrackerSettings()
    slow, ref, fast = (kernel_settings(cfg, rate) for rate in (60.0, 100.0, 240.0))
    for name, seconds in (("switch_frames", cfg.switch_time), ("rigid_frames", cfg.rigid_time),
                          ("refit_every", cfg.refit_interval)):  # fmt: skip
        assert [getattr(k, name) for k in (slow, ref, fast)] == [
            round(seconds * r) for r in (60, 100, 240)
        ], name
    assert ref.confirm_hits == 3 and fast.confirm_hits == 7 and slow.confirm_hits == 2


def test_rates_per_frame_keep_their_time_constant_and_are_exact_at_100_hz():
    cfg = TrackerSettings()
    assert kernel_settings(cfg, 100.0).offset_rate == cfg.offset_rate  # bit for bit
    for rate in (60.0, 240.0):
        k = kernel_settings(cfg, rate)
        # what is left of a deviation after 0.1 s is the same at every rate
        left = (1 - k.offset_rate) ** (0.1 * rate)
        assert left == pytest.approx((1 - cfg.offset_rate) ** 10, rel=1e-12)
