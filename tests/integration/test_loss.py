"""The Eq. 4 loss is informative: the true skeleton scores well, wrong skeletons badly."""

from functools import partial

import numpy as np
import pytest

from experiments.landscape import landscape
from tests.conftest import map_on_both_cores
from tracker.body.template import load_template
from tracker.synthetic.simulate import simulate_recording
from tracker.tracking.track import track

N_RANDOM = 100  # README reports the same check with 500


def _loss(rec, parameters):
    return track(rec, rec.truth.skeleton().template.skeleton(parameters)).loss


@pytest.fixture(scope="module")
def small():
    return {ds: simulate_recording(ds, 0, "small", seed=0) for ds in ("sheep", "female", "male")}


@pytest.mark.parametrize("dataset", ["sheep", "female", "male"])
def test_ground_truth_beats_skeletons_drawn_from_the_papers_box(small, dataset):
    rec = small[dataset]
    tpl = rec.truth.skeleton().template
    truth = track(rec, rec.truth.skeleton()).loss
    rng = np.random.default_rng(0)
    b0 = tpl.default_parameters()
    drawn = [b0 * rng.uniform(0.5, 2.0, b0.size) for _ in range(N_RANDOM)]
    losses = map_on_both_cores(partial(_loss, rec), drawn)
    assert sum(loss < truth for loss in losses) <= 1  # best 2% of 100


def test_sheep_manual_guess_scores_clearly_worse_than_ground_truth(sheep_recording):
    tpl = load_template("sheep")
    truth = track(sheep_recording, sheep_recording.truth.skeleton()).loss
    guess = track(sheep_recording, tpl.skeleton(tpl.manual_guess_parameters())).loss
    assert guess > 1.5 * truth


def test_moving_one_parameter_away_from_the_truth_raises_the_loss_for_every_one(small):
    """Each of the sheep's 24 parameters scaled by 0.6 and 1.6 alone, loss averaged over the
    two small-profile recordings (Eq. 12), as issue 3 asks (see README, "Is the loss
    informative?")."""
    recs = [small["sheep"], simulate_recording("sheep", 1, "small", seed=0)]
    truth = recs[0].truth.skeleton()
    tpl = truth.template
    b = truth.parameters()

    def loss(params):
        return np.mean([track(rec, tpl.skeleton(params)).loss for rec in recs])

    base = loss(b)
    rises = []
    for j in range(tpl.n_parameters):
        moved = []
        for factor in (0.6, 1.6):
            c = b.copy()
            c[j] *= factor
            moved.append(loss(c))
        rises.append(np.mean(moved) > base)
    assert all(rises), [n for n, r in zip(tpl.parameter_names, rises, strict=True) if not r]


def test_on_the_small_profile_the_loss_is_lowest_at_the_truth_and_rises_away_from_it():
    """Issue 19's landscape bar, on the small profile of the body that meets it there (the
    sheep, two 8-s recordings; README's table has the other bodies and profiles, which miss
    it): of 20 skeletons at each log-radius 0.05, 0.1 and 0.2 from the truth, at least 95%
    score worse than it; the loss ranks the skeletons as their joint difference to the
    truth does (Spearman >= 0.8), and rises along every cut (Kendall tau >= 0.8)."""
    row = landscape(bodies=("sheep",), profile="small", n_dirs=20, seed=0)["sheep"]
    assert min(row["worse_share"][r] for r in ("0.05", "0.1", "0.2")) >= 0.95, row["worse_share"]
    assert row["spearman"] >= 0.8
    assert row["cut_kendall_min"] >= 0.8, row["cut_kendall"]
