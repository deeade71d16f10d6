"""optimizers.skopt_gp: scikit-optimize's GP on standardised losses."""

from benchmarks import Branin
from optimizers import get_optimizer


def _suggestions(scale: float) -> list[dict]:
    bench = Branin()
    opt = get_optimizer("skopt-gp")(bench.configuration_space(), seed=0, n_initial_points=3)
    out = []
    for _ in range(8):
        trial = opt.ask()
        opt.tell(trial, scale * bench.evaluate(trial.config).loss)
        out.append(trial.config)
    return out


def test_its_suggestions_do_not_depend_on_the_unit_of_the_losses():
    # Branin's losses scaled into the skeleton losses' range (by 2**-10, exactly): EI's
    # margin xi is in units of the losses' spread, not of the losses
    assert _suggestions(2.0**-10) == _suggestions(1.0)
