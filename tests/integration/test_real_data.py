"""Item 4: the real labeled C3D files, labels stripped, degraded (10% occlusion bursts, two
ghosts per frame), tracked with the human template fitted to each file's subject by
``bonebench fit`` (``make fit-real``; the fitted templates are in tests/data/fitted/), and
scored.

Skipped when ../shared/data/real/ is absent. The issue's bars are tested as they are, on
every file (seed 0), with no list of files excused from them; over the six files (n = 6,
14,398 frames) a bar on the mean purity says how far above the issue's bar the tracker
stays; the copies of HDM05, which no tracker can tell from their markers, get a bar on
chance.
"""

from __future__ import annotations

import math

import pytest

pytest.importorskip("ezc3d")
from experiments.real_validation import (  # noqa: E402
    BAR,
    bars,
    format_table,
    ghost_sources,
    validate_file,
    validate_real,
)
from tests.conftest import DATA, REAL_DATA
from tracker.body.template import load_template  # noqa: E402

REAL_DIR = REAL_DATA
FRAMES = {  # from the table in REAL_DIR / README.md
    "01_01": 2751,
    "85_02": 810,
    "85_12": 4499,
    "HDM_mm_01-02_03_120": 3990,
    "cmu_02_05": 1854,
    "cmu_dribble_shoot_basketball": 494,
}
HDM = "HDM_mm_01-02_03_120"
SMALL = "cmu_dribble_shoot_basketball"
FITTED_DIR = DATA / "fitted"
FITTED = {  # file -> the fit of its subject (make fit-real)
    "01_01": "01",
    "85_02": "85",
    "85_12": "85",
    HDM: "hdm05-mm",
    "cmu_02_05": "02",
    SMALL: "dribble",
}


# Measured today with the fitted templates, seed 0: purity 0.985, 0.964, 0.979, 0.985,
# 0.983, 0.991 (in FRAMES' order; mean 0.981, standard deviation 0.009, so the mean of six
# moves about 0.004); every file tracked with no frame lost (1, 0, 0, 2, 0, 0
# re-initializations). The mean's bar, 0.97, is three of those 0.004 below today: a change
# costing more than a point of purity on average fails it, noise of single files does not.
PURITY_MEAN = 0.97


@pytest.fixture(scope="module")
def skeletons():
    return {
        stem: load_template(FITTED_DIR / f"{fit}.toml").skeleton() for stem, fit in FITTED.items()
    }


@pytest.fixture(scope="module")
def rows(skeletons):
    if not REAL_DIR.is_dir():
        pytest.skip(f"real C3D recordings not found at {REAL_DIR}")
    return {row["file"]: row for row in validate_real(REAL_DIR, skeletons, seed=0)}


def _row(rows, stem):
    if stem not in rows:
        pytest.skip(f"{REAL_DIR / (stem + '.c3d')} is absent")
    return rows[stem]


@pytest.mark.parametrize("stem", FRAMES)
def test_scores_are_computed_and_sane(rows, stem):
    r = _row(rows, stem)
    assert r["n_frames"] == FRAMES[stem]
    assert r["template"] == "human_male_fitted"
    assert r["occlusion_share"] == pytest.approx(0.10, abs=0.002)
    assert 0.8 < r["purity"] <= 1.0  # far lower would mean a broken pipeline, not a bar
    assert r["purity_literal"] <= r["purity"]
    assert 0.3 < r["labeled_share"] <= 1.0
    assert 0.0 <= r["frames_without_loss"] <= 1.0
    assert r["reinitializations"] >= 0
    assert r["no_lost_track"] == (r["frames_without_loss"] == 1)
    assert r["fps"] > 0
    assert 0.5 < r["added_ghost_unlabeled"] <= 1.0
    if stem == HDM:
        assert set(r["file_ghost_unlabeled_by_label"]) == {"*0=LFHD", "*1=CLAV", "*2=LFWT"}
        assert 0.0 <= r["copy_unlabeled"] <= 1.0
        assert 0.0 <= r["file_ghost_unlabeled"] <= 1.0
    else:
        assert math.isnan(r["file_ghost_unlabeled"]) and math.isnan(r["copy_unlabeled"])
        assert r["file_ghost_unlabeled_by_label"] == {}


def test_table_has_a_row_per_file(rows):
    table = format_table(list(rows.values())).splitlines()
    assert len(table) == 2 + len(rows)
    assert table[0].startswith("| file | seed | template | frames | purity |")
    assert all(line.count("|") == table[0].count("|") for line in table)


def test_hdm_ghosts_are_exact_copies():
    path = REAL_DIR / f"{HDM}.c3d"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    assert ghost_sources(path) == {"*0": "LFHD", "*1": "CLAV", "*2": "LFWT"}


def test_skeleton_per_file_by_mapping_or_function(rows, skeletons, tmp_path):
    skeleton = skeletons[SMALL]
    src = REAL_DIR / f"{SMALL}.c3d"
    if not src.is_file():
        pytest.skip(f"{src} is absent")
    (tmp_path / src.name).symlink_to(src)
    by_map = validate_real(tmp_path, {SMALL: skeleton})
    by_fn = validate_real(tmp_path, lambda stem: skeleton)
    same = validate_file(src, skeleton)
    for r in (by_map[0], by_fn[0]):
        assert r.keys() == same.keys()
        for key in r.keys() - {"fps"}:
            a, b = r[key], same[key]
            assert a == b or (math.isnan(a) and math.isnan(b)), key
    assert same["purity"] == rows[SMALL]["purity"]


@pytest.mark.parametrize("stem", FRAMES)
def test_bar_purity(rows, stem):
    assert bars(_row(rows, stem))["purity"], f"purity {rows[stem]['purity']:.3f} < {BAR}"


def test_purity_over_the_six_files_stays_well_above_the_bar(rows):
    purity = {stem: _row(rows, stem)["purity"] for stem in FRAMES}
    assert sum(purity.values()) / len(purity) >= PURITY_MEAN, purity


@pytest.mark.parametrize("stem", FRAMES)
def test_bar_no_lost_track(rows, stem):
    r = _row(rows, stem)
    assert bars(r)["no_lost_track"], (r["frames_without_loss"], r["reinitializations"])


@pytest.mark.parametrize("stem", FRAMES)
def test_every_file_is_tracked_facing_forwards(rows, stem):
    # left and right markers on their own side of the tracked body, not swapped by a body
    # tracked facing backwards
    r = _row(rows, stem)
    assert math.isnan(r["sides_right"]) or r["sides_right"] >= 0.9, r["sides_right"]


def test_a_start_that_fits_best_facing_backwards_is_tracked_facing_forwards(skeletons):
    # the dribble's degraded seed-5 start frame is explained best by the body facing
    # backwards; tracked for a second, that facing loses to the right one
    from experiments.real_validation import degrade, read_c3d
    from tracker.tracking.evaluate import sides_right
    from tracker.tracking.track import TrackerSettings, track

    path = REAL_DIR / f"{SMALL}.c3d"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    rec = degrade(read_c3d(path, seed=5), 0.10, 2, seed=5)
    sk = skeletons[SMALL]
    one_frame = track(rec, sk, settings=TrackerSettings(facing_window=0.0))
    followed = track(rec, sk)
    assert sides_right(rec, sk, one_frame) < 0.1
    assert sides_right(rec, sk, followed) > 0.9
    assert followed.loss < one_frame.loss


# The literal ghost bar (each *N row unlabeled in 95% of its frames) cannot be met:
# *0, *1 and *2 are exact copies of LFHD, CLAV and LFWT, identical rows. Of two identical
# rows the tracker labels the first (Recording.repeated_points marks the second) and the
# degradation shuffles every frame, so which of the two keeps the label is a coin toss
# (measured today: the *N row unlabeled in 50.6%, 49.7%, 54.1% of its 3990 frames). The
# decidable bar is the next test's; this one holds the coin toss, each share within 0.35 to
# 0.65. Outside, the copies would be told apart from their markers by something other than
# row order (as the strict xfail this replaces showed by an XPASS if the literal bar was met).
GHOST_CHANCE = (0.35, 0.65)


def test_hdm_copies_keep_the_label_about_as_often_as_their_markers(rows):
    shares = _row(rows, HDM)["file_ghost_unlabeled_by_label"]
    assert all(GHOST_CHANCE[0] <= s <= GHOST_CHANCE[1] for s in shares.values()), shares


def test_bar_hdm_copies_do_not_become_second_markers(rows):
    assert _row(rows, HDM)["copy_unlabeled"] == 1.0


def test_cli_validates_each_file_with_the_fit_that_covers_it_and_the_template(tmp_path, capsys):
    from bonebench.cli import main
    from runner.fit import fit

    src = REAL_DIR / f"{SMALL}.c3d"
    if not src.is_file():
        pytest.skip(f"{src} is absent")
    (tmp_path / "c3d").mkdir()
    (tmp_path / "c3d" / src.name).symlink_to(src)
    fit("human_male", [src], tmp_path / "fits" / "one", optimizer="random",
        budget_frames=FRAMES[SMALL], progress=False)  # fmt: skip
    capsys.readouterr()
    code = main(["validate-real", "--folder", str(tmp_path / "c3d"),
                 "--fits", str(tmp_path / "fits")])  # fmt: skip
    tables = capsys.readouterr().out.split("\n\n")
    assert code == 0 and len(tables) == 4  # scores, fit against template, bones, methods
    rows = tables[0].splitlines()[2:]
    assert rows[0].startswith(f"| {SMALL} | 0 | human_male_fitted | {FRAMES[SMALL]} |")
    assert rows[1].startswith(f"| {SMALL} | 0 | human_male | {FRAMES[SMALL]} |")
    compared = tables[1].splitlines()  # the fit against the template it started from
    assert compared[0].startswith("| file | seed | Eq. 4 loss |") and len(compared) == 3
    assert compared[2].startswith(f"| {SMALL} | 0 | ")
    bones = tables[2].splitlines()  # the fit's bones against the references from the labels
    assert bones[0].startswith("Bone lengths against references from the labels alone")
    assert [r.split(" | ")[1] for r in bones[3:]] == ["thigh", "shank", "upper_arm", "forearm"]
    assert tables[3].startswith("- thigh: functional: sphere fit")


def test_a_fits_folder_without_fit_outputs_is_refused_by_name(tmp_path, capsys):
    from bonebench.cli import main

    (tmp_path / "c3d").mkdir()
    (tmp_path / "fits").mkdir()
    (tmp_path / "fits" / "01.toml").write_text("# a template, not a fit output\n")
    code = main(["validate-real", "--folder", str(tmp_path / "c3d"),
                 "--fits", str(tmp_path / "fits")])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and f"{tmp_path / 'fits'}: no bonebench fit outputs here" in err


def test_several_seeds_give_a_row_each_and_a_table_of_mean_and_range(tmp_path, capsys):
    from bonebench.cli import main

    src = REAL_DIR / f"{SMALL}.c3d"
    if not src.is_file():
        pytest.skip(f"{src} is absent")
    (tmp_path / src.name).symlink_to(src)
    assert main(["validate-real", "--folder", str(tmp_path), "--seed", "0", "1"]) == 0
    out = capsys.readouterr().out.split("\n\n")
    rows, spread = out[0].splitlines()[2:], out[1].splitlines()
    assert [r.split(" | ")[1] for r in rows] == ["0", "1"]
    assert spread[0].startswith("| file | seeds | purity, mean (min-max) |")
    assert spread[2].startswith(f"| {SMALL} | 0,1 | ")


def test_references_from_the_real_labels_are_anatomical_where_given(real_data):
    """Every bone the labels give a reference for lies within adult ranges (a sphere fit
    over too small a range of motion gave a 15-cm upper arm before the range rule)."""
    from tracker.body.reference_lengths import (
        labeled_trajectories,
        reference_lengths,
        subject_references,
    )
    from tracker.io.c3d import read_c3d

    plausible = {"thigh": (0.33, 0.50), "shank": (0.33, 0.50), "upper_arm": (0.24, 0.36),
                 "forearm": (0.21, 0.33)}  # fmt: skip
    given = 0
    for path in sorted(real_data.glob("*.c3d")):
        for bone, ref in subject_references(reference_lengths(labeled_trajectories(
                read_c3d(path)))).items():  # fmt: skip
            if math.isfinite(ref.length):
                given += 1
                lo, hi = plausible[bone]
                assert lo <= ref.length <= hi, (path.stem, bone, ref.length)
    assert given >= 12  # of 24: the others are refused for a small range or unequal sides
