"""One run: ask, evaluate, tell until the budget (in cost units, frames for the skeleton
benchmark) is spent, appending every evaluation to ``trace.jsonl``.

A run always executes in its own interpreter (``python -m runner ROOT SPEC``),
started by the scheduler with ``PYTHONHASHSEED=0`` and one thread per numeric library, so
that SMAC (whose trace depends on the hash seed) is reproducible, and a run that segfaults
or is killed fails alone. Resuming replays the trace through ``ask``/``tell``: every replayed
suggestion must equal the recorded one, or the run stops with a clear error (the trace is
left as it is).
A larger budget than ``run.json``'s continues the run: ``run.json`` is rewritten with the
new budget (the analysis reads it there), the earlier one kept under ``continued``.
A new run records the benchmark's signature in ``run.json`` (:mod:`runner.signature`);
before a run resumes or continues, :mod:`runner.resume` checks that its objective is still
the one of its trace (the signature, the last evaluation) and compares package versions.

Faults: an evaluation that raises (or returns a non-finite loss) is recorded with status
``crashed`` and told to the optimizer as the worst loss of the run so far (``1.0`` before
any loss is known), with an empty info: the one crash rule (``optimizers.base.crash_loss``),
documented on ``optimizers.Optimizer.tell``. It costs what the evaluation would have cost
(``Benchmark.nominal_cost``: the frames from its start frame on, at the trial's
fidelity), so the budget still runs out. A multi-fidelity optimizer's trial is evaluated at
its fidelity, recorded with it (``fidelity``, and ``reduced`` when its loss is not the full
one: the validation then does not reuse it). An
optimizer that raises fails its run: the traceback goes to ``error.txt`` and
``result.json`` says ``failed``.

One process executes a run at a time (:mod:`runner.guard`: a lock on the run's folder, and
a run started by the scheduler ends with the process that started it), so a run started
again after its worker died appends to its trace alone.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
import traceback
from pathlib import Path

from runner import resume
from runner.environment import environment
from runner.guard import END_WITH_PARENT, RunBusy, end_with_parent, hold_run
from runner.jsonfile import write_json
from runner.objective import objective_identity, recordings_folder
from runner.signature import run_signature
from runner.study import RunSpec, StudyError
from runner.trace import TraceWriter, read_trace, repair_torn_tail

__all__ = ["execute_run", "make_benchmark"]


class ReplayError(StudyError):
    """Resuming a run, the optimizer did not suggest what the trace recorded."""


class OptimizerCrash(Exception):
    """The optimizer raised in ask or tell."""


def make_benchmark(spec: RunSpec, root: Path):
    """The benchmark a run optimizes; skeleton recordings are read from (or, if absent,
    simulated into) ``<root>/recordings/<profile>-seed<data seed>/<dataset>/``, or, for a
    set without a dataset, from the files in ``benchmark_options["recordings"]``."""
    from benchmarks.registry import get_benchmark

    cls = get_benchmark(spec.benchmark)
    if spec.benchmark != "skeleton":  # the skeleton benchmark's recordings are the runner's
        return cls(**spec.benchmark_options)
    if spec.dataset is None:  # the user's own recordings: benchmark_options has them
        return cls(
            "own", objective=spec.objective, start_frame=spec.start_frame,
            **spec.benchmark_options,
        )  # fmt: skip
    from tracker.synthetic.simulate import simulate_dataset

    paths = simulate_dataset(
        spec.dataset, recordings_folder(root, spec.profile, spec.data_seed), spec.profile,
        spec.data_seed,
    )  # fmt: skip
    if spec.recording is not None:
        paths = [p for p in paths if p.stem == spec.recording]
    return cls(
        spec.dataset, objective=spec.objective, start_frame=spec.start_frame,
        profile=spec.profile, seed=spec.data_seed, recordings=paths, **spec.benchmark_options,
    )  # fmt: skip


def _components(info: dict) -> dict:
    """Mean loss components of an evaluation (over its instances, if several)."""
    per = list(info["instances"].values()) if "instances" in info else [info]
    keys = [k for k in per[0] if k.startswith("mean_")]
    return {k[5:]: sum(p[k] for p in per) / len(per) for k in keys}


def run_conflict(folder: Path, spec: RunSpec) -> str | None:
    """Why ``folder`` cannot hold ``spec`` (its ``run.json`` is of other settings, or
    unreadable), or None if it can (no run there yet, or the same run)."""
    try:
        meta = json.loads((folder / "run.json").read_text())
        old = RunSpec.from_dict(meta["spec"])
    except FileNotFoundError:
        return None
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        return f"{folder}/run.json is unreadable ({exc}); move the folder away"
    if spec.benchmark == "skeleton":
        from benchmarks.skeleton import SkeletonBenchmark

        made = meta.get("benchmark", {}).get("version")
        if made != SkeletonBenchmark.version:
            return (f"{folder}: holds a run of skeleton benchmark version {made}, but this is "
                    f"version {SkeletonBenchmark.version} (the objective changed); give the "
                    "study another name or move that folder away")  # fmt: skip
    differ = old.same_run(spec)
    if differ:
        return (f"{folder}: holds a run with other settings ({', '.join(differ)}); give the "
                "study another name or move that folder away")  # fmt: skip
    return None


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S%z")


def _check_run_json(root: Path, spec: RunSpec, bench, records: list[dict], session) -> None:
    """Write ``run.json`` for a new run, with the benchmark's signature. A run that has one
    is resumed only if :mod:`runner.resume`'s checks pass (else :class:`ResumeError`); a run
    continued to another budget gets that budget in its spec (the analysis reads it there)
    and the earlier one under ``continued``; other package versions than recorded go under
    ``resumed`` with a warning. Everything else stays as first recorded (the benchmark's
    meta with the objective's identity, :mod:`runner.objective`, among it)."""
    folder = root / spec.path
    conflict = run_conflict(folder, spec)
    if conflict:
        raise StudyError(conflict)
    path = folder / "run.json"
    identity = objective_identity(spec, root)
    signature = run_signature(spec, root, bench, identity, session)
    packages = resume.result_packages(spec.optimizer)
    now = environment(extra=packages)
    if not path.exists():
        write_json(path, {
            "format": 1, "spec": spec.as_dict(), "environment": now, "created": _now(),
            "benchmark": {**bench.meta, "identity": identity, "signature": signature},
        })  # fmt: skip
        return
    meta = json.loads(path.read_text())
    changes = resume.package_changes(meta["environment"], now, packages)
    try:
        resume.check_signature(folder, meta["benchmark"].get("signature"), signature)
        resume.check_last_evaluation(folder, bench, spec, records)
    except resume.ResumeError as exc:
        if not changes:
            raise
        raise resume.ResumeError(f"{exc}. Since it started these changed, perhaps why: "
                                 + resume.listed(changes)) from None  # fmt: skip
    before = json.dumps(meta, sort_keys=True)
    meta["benchmark"].setdefault("signature", signature)  # made before signatures: now
    if changes:
        print(resume.packages_warning(changes, 1), file=sys.stderr, flush=True)
        meta.setdefault("resumed", []).append({"at": _now(), "packages": changes})
    if meta["spec"]["budget"] != spec.budget:
        meta.setdefault("continued", []).append({"budget": meta["spec"]["budget"], "until": _now()})
        meta["spec"]["budget"] = spec.budget
    if json.dumps(meta, sort_keys=True) != before:
        write_json(path, meta)


def _replay(opt, records, folder):
    for rec in records:
        trial = opt.ask()
        recorded = (rec["config"], rec["instance"], rec.get("fidelity"))
        if (trial.config, trial.instance, trial.fidelity) != recorded:
            raise ReplayError(
                f"{folder}: resuming, {opt.name} suggested {trial.config} on "
                f"{trial.instance} (fidelity {trial.fidelity}) as trial {trial.id}, but the "
                f"trace recorded {rec['config']} on {rec['instance']} (fidelity "
                f"{rec.get('fidelity')}); the optimizer is not deterministic for this seed, so "
                "the run cannot be resumed (its trace is kept as it is)"
            )
        opt.tell(trial, rec["told_loss"], rec.get("info") or {})


def execute_run(spec: RunSpec, root: str | Path, session: str | None = None) -> dict:
    """Run (or resume, or skip if finished) one run; returns its ``result.json`` content.
    ``session``: the study invocation's, under which a set's runs share one computation of
    the benchmark's signature (None: this run computes its own)."""
    root = Path(root)
    folder = root / spec.path
    folder.mkdir(parents=True, exist_ok=True)
    try:
        with hold_run(folder):
            return _execute(spec, root, folder, session)
    except RunBusy as exc:  # the folder is the other process's: nothing written
        return {"status": "failed", "error": str(exc)}


def _execute(spec: RunSpec, root: Path, folder: Path, session: str | None) -> dict:
    from optimizers.base import crash_loss
    from optimizers.registry import get_optimizer

    trace_path = folder / "trace.jsonl"
    started = time.perf_counter()
    bench = make_benchmark(spec, root)
    repair_torn_tail(trace_path)
    records = read_trace(trace_path)
    spent = sum(r["cost"] for r in records)
    result = {"status": "running", "replayed": len(records)}
    try:
        _check_run_json(root, spec, bench, records, session)
        try:
            cls = get_optimizer(spec.optimizer)
            fidelity = {"fidelity_space": bench.fidelity_space()} if cls.multi_fidelity else {}
            opt = cls(
                bench.configuration_space(spec.seed), bench.instances, seed=spec.seed,
                **fidelity, **spec.optimizer_options,
            )  # fmt: skip
            _replay(opt, records, folder)
        except ReplayError:
            raise
        except Exception as exc:
            raise OptimizerCrash(exc) from exc
        worst = max((r["told_loss"] for r in records), default=None)
        with TraceWriter(trace_path) as out:
            while spent < spec.budget:
                rec = _step(opt, bench, spec, crash_loss(worst))
                spent += rec["cost"]
                rec["spent"] = spent
                tell_exc = rec.pop("tell_error_exc", None)
                out.append(rec)  # recorded even when tell failed: nothing evaluated is lost
                records.append(rec)
                worst = rec["told_loss"] if worst is None else max(worst, rec["told_loss"])
                if tell_exc is not None:
                    raise OptimizerCrash(tell_exc) from tell_exc
        result["status"] = "finished"
    except (ReplayError, resume.ResumeError) as exc:
        result.update(status="failed", error=str(exc))
    except OptimizerCrash as crash:
        exc = crash.__cause__ or crash.args[0]
        with open(folder / "error.txt", "a") as f:
            f.write(f"--- {time.strftime('%Y-%m-%dT%H:%M:%S%z')} optimizer {spec.optimizer}\n")
            f.write("".join(traceback.format_exception(exc)))
        result.update(status="failed", error=f"{type(exc).__name__}: {exc}")
    result.update(_summary(records, spec))
    result["wall_time"] = time.perf_counter() - started
    write_json(folder / "result.json", result)
    return result


def _step(opt, bench, spec, crashed_loss) -> dict:
    """Ask, evaluate, tell one trial; a crashed evaluation is told ``crashed_loss``."""
    t0 = time.perf_counter()
    try:
        trial = opt.ask()
    except Exception as exc:
        raise OptimizerCrash(exc) from exc
    ask_time = time.perf_counter() - t0
    cpu0, wall0 = time.process_time(), time.perf_counter()
    try:
        ev = bench.evaluate(trial.config, instance=trial.instance, seed=spec.seed,
                            fidelity=trial.fidelity)  # fmt: skip
        loss, cost, info, status, error = ev.loss, ev.cost, ev.info, "ok", None
        if not math.isfinite(loss):
            raise ValueError(f"the benchmark returned a non-finite loss {loss}")
    except Exception as exc:  # recorded, penalised, and the run goes on
        loss, info, status = None, {}, "crashed"
        cost = bench.nominal_cost(trial.config, trial.instance, trial.fidelity)
        error = f"{type(exc).__name__}: {exc}"
    cpu_time, wall_time = time.process_time() - cpu0, time.perf_counter() - wall0
    told = loss if loss is not None else crashed_loss
    rec = {
        "trial": trial.id, "config": trial.config, "instance": trial.instance,
        "status": status, "loss": loss, "told_loss": told, "cost": cost,
        "components": _components(info) if info else {}, "info": info,
    }  # fmt: skip
    if trial.fidelity is not None:  # a multi-fidelity trial; "reduced": not the full loss
        rec.update(fidelity=trial.fidelity, reduced=bench.reduces(trial.fidelity))
    if error:
        rec["error"] = error
    t0 = time.perf_counter()
    try:
        opt.tell(trial, told, info)
        rec["incumbent"] = opt.incumbent()
    except Exception as exc:
        rec["tell_error"] = f"{type(exc).__name__}: {exc}"
        rec["tell_error_exc"] = exc
    rec.update(cpu_time=cpu_time, wall_time=wall_time, ask_time=ask_time,
               tell_time=time.perf_counter() - t0)  # fmt: skip
    return rec


def _summary(records, spec) -> dict:
    ok = [r for r in records if r["status"] == "ok"]
    full = [r for r in ok if not r.get("reduced")]  # a lower fidelity's loss is no full one
    best = min(full, key=lambda r: r["loss"]) if full else None
    opt_time = sum(r["ask_time"] + r["tell_time"] for r in records)
    eval_time = sum(r["wall_time"] for r in records)
    return {
        "trials": len(records),
        "crashed_evaluations": len(records) - len(ok),
        "spent": sum(r["cost"] for r in records),
        "budget": spec.budget,
        "best_loss": best["loss"] if best else None,
        "incumbent": records[-1].get("incumbent") if records else None,
        "optimizer_time": opt_time,
        "evaluation_time": eval_time,
        "optimizer_share": opt_time / (opt_time + eval_time) if records else None,
    }


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) not in (2, 3):
        print("usage: python -m runner RESULTS_ROOT SPEC_JSON [SESSION]", file=sys.stderr)
        return 2
    if os.environ.get(END_WITH_PARENT):  # started by the scheduler: end with it
        end_with_parent(os.getppid())
    spec = RunSpec.from_dict(json.loads(argv[1]))
    result = execute_run(spec, argv[0], session=argv[2] if len(argv) == 3 else None)
    if result["status"] != "finished":
        print(f"run failed: {result.get('error')}", file=sys.stderr)
    return 0 if result["status"] == "finished" else 1


if __name__ == "__main__":
    sys.exit(main())
