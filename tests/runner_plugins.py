"""Plugins the runner tests load by 'module:Class' path in a child process: benchmarks
whose evaluations crash (in part of the space, or always), whose function changes with
an environment variable, or that are slow and count their evaluations (for fault tests),
and optimizers that crash, are not deterministic or score each trial on one instance."""

import json
import os
import random
import time

from benchmarks import Branin, Evaluation, ShiftedQuadratic
from benchmarks.skeleton import SkeletonBenchmark
from optimizers.base import Trial
from optimizers.random_search import RandomSearch


class CrashingBranin(Branin):
    """Branin that raises for x1 > 5 (about a third of the box)."""

    name = "crashing-branin"

    def _evaluate(self, values, instance, seed):
        if values["x1"] > 5.0:
            raise RuntimeError(f"simulated tracker failure at x1={values['x1']:.3f}")
        return super()._evaluate(values, instance, seed)


class DriftingBranin(Branin):
    """Branin plus ``BONEBENCH_TEST_DRIFT`` (a number; 0 when unset): a benchmark whose
    function changes between two runs of a study, as edited code would change it. With
    ``BONEBENCH_TEST_DRIFT_AT`` set to a value of x1, only there."""

    name = "drifting-branin"

    def _evaluate(self, values, instance, seed):
        ev = super()._evaluate(values, instance, seed)
        at = os.environ.get("BONEBENCH_TEST_DRIFT_AT")
        if at is not None and values["x1"] != float(at):
            return ev
        return Evaluation(ev.loss + float(os.environ.get("BONEBENCH_TEST_DRIFT", "0")), ev.cost)


class SlowQuadratic(ShiftedQuadratic):
    """ShiftedQuadratic that sleeps ``BONEBENCH_TEST_DELAY`` seconds (0 when unset) per
    evaluation, so a fault test can kill a process in the middle of its work, and, with
    ``BONEBENCH_TEST_EVALUATIONS`` naming a file, appends one JSON line per evaluation to
    it (``{"config", "instance", "seed"}``, written before the sleep): what was
    evaluated, also by processes killed later."""

    name = "slow-quadratic"

    def _evaluate(self, values, instance, seed):
        log = os.environ.get("BONEBENCH_TEST_EVALUATIONS")
        if log:
            line = json.dumps({"config": values, "instance": instance, "seed": seed})
            fd = os.open(log, os.O_WRONLY | os.O_APPEND | os.O_CREAT)
            try:
                os.write(fd, line.encode() + b"\n")  # one write: lines never interleave
            finally:
                os.close(fd)
        time.sleep(float(os.environ.get("BONEBENCH_TEST_DELAY", "0")))
        return super()._evaluate(values, instance, seed)


class CrashingSkeleton(SkeletonBenchmark):
    """The skeleton benchmark with a tracker that always fails."""

    def _evaluate(self, values, instance, seed, fidelity=None):
        raise RuntimeError("simulated tracker failure")


class CrashingOptimizer(RandomSearch):
    """Random search that raises on its sixth suggestion."""

    name = "crashing"

    def _ask(self, trial_id):
        if trial_id == 5:
            raise RuntimeError("simulated optimizer bug")
        return super()._ask(trial_id)


class UnseededOptimizer(RandomSearch):
    """Random search that ignores its seed: resuming it cannot replay its trace."""

    name = "unseeded"

    def _ask(self, trial_id):
        self._space.seed(random.SystemRandom().randrange(2**31))
        return super()._ask(trial_id)


class OneInstanceOptimizer(RandomSearch):
    """Random search that scores each trial on one instance, in turn: its incumbents are
    seen on one instance only, so the validation has the others to track."""

    name = "one-instance"
    chooses_instances = True

    def _ask(self, trial_id):
        trial = super()._ask(trial_id)
        return Trial(trial_id, trial.config, self.instances[trial_id % len(self.instances)])


class RacingOptimizer(RandomSearch):
    """Random search that declares it races: ``fit`` must ask the class, not its name."""

    name = "racing"
    racing = True

    def __init__(self, space, instances=("default",), seed=0, include_default=False):
        super().__init__(space, instances, seed)
