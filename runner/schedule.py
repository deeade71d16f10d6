"""Execute a study's runs on a local process pool (default: all cores) or on an existing
``dask.distributed`` cluster. Either way each run is its own interpreter (see
:mod:`runner.execute`); on a cluster the results folder must be on a file system the
workers share, as on SLURM or PBS clusters (dask-jobqueue).

Finished runs are skipped; unfinished ones resume from their trace (after the checks of
:mod:`runner.resume`; other package versions than a run started with are one warning per
invocation). A progress bar counts runs done and budget spent (read from the traces as
they grow); a line per finished run says how it went. One invocation is one session: a
set's runs compute the benchmark's signature once between them (:mod:`runner.signature`).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from runner import resume
from runner.environment import package_versions
from runner.execute import make_benchmark, run_conflict
from runner.guard import END_WITH_PARENT
from runner.objective import recordings_folder
from runner.study import RunSpec, Study

__all__ = ["StudySummary", "run_study", "run_in_child"]

# One thread per numeric library, hash seed fixed: SMAC's trace depends on it.
CHILD_ENV = {
    "PYTHONHASHSEED": "0",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
}
PROJECT_ROOT = Path(__file__).resolve().parents[1]
_CHILDREN: set[subprocess.Popen] = set()  # runs executing in this process's pool
_LOCK = threading.Lock()


def _stop_children() -> None:
    """Interrupted (Ctrl-C): stop the running runs; their traces hold every complete line
    and the next ``bonebench run`` resumes them."""
    with _LOCK:
        for proc in _CHILDREN:
            if proc.poll() is None:
                proc.terminate()


@dataclass
class StudySummary:
    finished: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    evaluations: int = 0
    crashed_evaluations: int = 0
    wall_time: float = 0.0
    frames: float = 0.0  # cost (frames tracked) of the runs that ran in this call
    evaluation_time: float = 0.0  # their workers' seconds in evaluations

    @property
    def frames_per_s(self) -> float | None:
        """Frames tracked per second of a worker's evaluation time (one core each)."""
        return self.frames / self.evaluation_time if self.evaluation_time > 0 else None

    def line(self, name: str) -> str:
        n = len(self.finished) + len(self.skipped) + len(self.failed)
        speed = self.frames_per_s
        return (
            f"{name}: {n} runs: {len(self.finished)} ran to the end, {len(self.skipped)} "
            f"were already done, {len(self.failed)} failed; {self.evaluations} evaluations "
            f"({self.crashed_evaluations} crashed); {self.wall_time:.0f} s"
            + (f"; {speed:.0f} frames/s per worker" if speed is not None else "")
        )


def run_in_child(root: str, spec_dict: dict, session: str | None = None) -> dict:
    """Run one spec in a fresh interpreter (what a pool thread or a Dask task does), in
    the invocation's ``session``; returns its ``result.json``, or a failure if the child
    died without writing one."""
    spec = RunSpec.from_dict(spec_dict)
    folder = Path(root) / spec.path
    folder.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, **CHILD_ENV}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(PROJECT_ROOT), env.get("PYTHONPATH")]))
    env[END_WITH_PARENT] = "1"  # the run ends with this process (runner.guard)
    before = _read_result(folder)
    with open(folder / "log.txt", "ab") as log:
        proc = subprocess.Popen(
            [sys.executable, "-m", "runner", str(root), json.dumps(spec_dict),
             *([session] if session else [])],
            stdout=log, stderr=subprocess.STDOUT, env=env, cwd=str(PROJECT_ROOT),
        )  # fmt: skip
        with _LOCK:
            _CHILDREN.add(proc)
        try:
            proc.wait()
        finally:
            with _LOCK:
                _CHILDREN.discard(proc)
    result = _read_result(folder)
    if result is None or result == before and proc.returncode != 0:
        why = (f"killed by signal {-proc.returncode}" if proc.returncode < 0
               else f"exit status {proc.returncode}")  # fmt: skip
        return {"status": "failed", "error": f"the run's process ended ({why}); see {folder}"
                "/log.txt", "trials": None}  # fmt: skip
    return result


def _read_result(folder: Path) -> dict | None:
    try:
        return json.loads((folder / "result.json").read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def _is_done(root: Path, spec: RunSpec) -> bool:
    r = _read_result(root / spec.path)
    return bool(r and r.get("status") == "finished" and r.get("spent", 0) >= spec.budget)


class _Progress:
    """Polls the traces of running runs and moves a tqdm bar by the cost they add."""

    def __init__(self, root: Path, specs: list[RunSpec], show: bool):
        self.root, self.specs, self.show = root, specs, show
        self.offsets = {s.path: 0 for s in specs}
        self.spent = {s.path: 0.0 for s in specs}
        self._stop = threading.Event()
        self.bar = None
        if show:
            from tqdm import tqdm

            total = sum(s.budget for s in specs)
            quiet_log = not sys.stderr.isatty()  # a log file gets a line every 30 s
            self.bar = tqdm(total=total, unit="frames", unit_scale=True, desc="budget",
                            file=sys.stderr, dynamic_ncols=True,
                            mininterval=30 if quiet_log else 0.5)  # fmt: skip
        self._poll()
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def _poll(self):
        for s in self.specs:
            path = self.root / s.path / "trace.jsonl"
            try:
                with open(path, "rb") as f:
                    f.seek(self.offsets[s.path])
                    data = f.read()
            except FileNotFoundError:
                continue
            complete = data[: data.rfind(b"\n") + 1]
            self.offsets[s.path] += len(complete)
            for line in complete.splitlines():
                try:
                    self.spent[s.path] += json.loads(line)["cost"]
                except (json.JSONDecodeError, KeyError):
                    pass
        if self.bar is not None:
            done = sum(min(v, s.budget) for s, v in zip(self.specs, self.spent.values(),
                                                         strict=True))  # fmt: skip
            self.bar.update(done - self.bar.n)  # tqdm throttles by its mininterval

    def _loop(self):
        while not self._stop.wait(1.0):
            self._poll()

    def write(self, msg: str):
        if self.bar is not None:
            self.bar.write(msg)
        else:
            print(msg, flush=True)

    def runs(self, done: int, total: int):
        if self.bar is not None:
            self.bar.set_postfix_str(f"runs {done}/{total}")

    def close(self):
        self._stop.set()
        self.thread.join()
        self._poll()
        if self.bar is not None:
            self.bar.close()


def _describe(spec: RunSpec, r: dict) -> str:
    where = f"{spec.set_name}/{spec.optimizer}/{spec.seed_index}"
    if r["status"] != "finished":
        return f"{where}: FAILED: {r.get('error')}"
    share = r.get("optimizer_share")
    speed = r["spent"] / r["evaluation_time"] if r.get("evaluation_time") else 0.0
    best = "none at full fidelity" if r["best_loss"] is None else f"{r['best_loss']:.5g}"
    return (
        f"{where}: {r['trials']} trials, {r['spent']:.0f} spent, best loss "
        f"{best}, {r['crashed_evaluations']} crashed, optimizer time "
        f"{r['optimizer_time']:.1f} s ({100 * (share or 0):.0f}%), {speed:.0f} frames/s"
    )


def prepare_recordings(study: Study, root: Path, show: bool = True) -> None:
    """Simulate every dataset the study needs once, before any run starts (runs only read
    them; two runs never write one file)."""
    from tracker.synthetic.simulate import simulate_dataset

    for dataset, profile, seed in study.recordings_needed():
        simulate_dataset(dataset, recordings_folder(root, profile, seed), profile, seed,
                         progress=show)  # fmt: skip


def run_study(
    study: Study,
    root: str | Path | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> StudySummary:
    """Execute every run of ``study`` under ``root`` (default ``results/<study name>``)."""
    t0 = time.perf_counter()
    root = Path(root if root is not None else Path("results") / study.name).resolve()
    root.mkdir(parents=True, exist_ok=True)
    prepare_recordings(study, root, show=progress)
    summary = StudySummary()
    todo = []
    for spec in study.runs:
        conflict = run_conflict(root / spec.path, spec)
        if conflict:
            summary.failed[str(spec.path)] = conflict
        elif _is_done(root, spec):
            summary.skipped.append(str(spec.path))
            r = _read_result(root / spec.path)
            summary.evaluations += r["trials"]
            summary.crashed_evaluations += r["crashed_evaluations"]
        else:
            todo.append(spec)
    if todo:
        make_benchmark(todo[0], root)  # fail early, in this process, on a broken set-up
    todo.sort(key=lambda s: -s.budget)  # long runs first: no core idles at the end
    bar = _Progress(root, todo, progress)
    for line in _package_warnings(root, todo):
        bar.write(line)
    session = uuid.uuid4().hex
    try:
        for spec, result in _dispatch(todo, root, scheduler, workers, session):
            if result["status"] == "finished":
                summary.finished.append(str(spec.path))
            else:
                summary.failed[str(spec.path)] = result.get("error") or "unknown"
            summary.evaluations += result.get("trials") or 0
            summary.crashed_evaluations += result.get("crashed_evaluations") or 0
            summary.frames += result.get("spent") or 0.0
            summary.evaluation_time += result.get("evaluation_time") or 0.0
            bar.runs(len(summary.finished) + len(summary.failed), len(todo))
            bar.write(_describe(spec, result))
    finally:
        bar.close()
    summary.wall_time = time.perf_counter() - t0
    return summary


def _package_warnings(root: Path, todo: list[RunSpec]) -> list[str]:
    """One warning per distinct change of package versions among the runs that resume
    (each run's log says it too, and its ``run.json`` records it)."""
    runs: dict[str, int] = {}
    for spec in todo:
        try:
            recorded = json.loads((root / spec.path / "run.json").read_text())["environment"]
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            continue
        packages = resume.result_packages(spec.optimizer)
        now = {"packages": package_versions(packages)}
        changes = resume.package_changes(recorded, now, packages)
        if changes:
            key = json.dumps(changes, sort_keys=True)
            runs[key] = runs.get(key, 0) + 1
    return [resume.packages_warning(json.loads(k), n) for k, n in runs.items()]


def _dispatch(todo, root, scheduler, workers, session):
    """Yield (spec, result) as runs finish, on a thread pool of child processes or Dask."""
    if not todo:
        return
    if scheduler is None:
        n = workers or os.cpu_count() or 1
        pool = ThreadPoolExecutor(max_workers=n)
        try:
            futures = {pool.submit(run_in_child, str(root), s.as_dict(), session): s
                       for s in todo}  # fmt: skip
            for fut in as_completed(futures):
                yield futures[fut], fut.result()
        except BaseException:  # Ctrl-C, or the caller stopped early: start nothing more
            pool.shutdown(wait=False, cancel_futures=True)
            _stop_children()
            raise
        pool.shutdown()
        return
    from dask.distributed import Client
    from dask.distributed import as_completed as dask_completed

    with Client(scheduler, timeout="30s") as client:
        futures = {}
        for s in todo:
            key = f"bonebench-{s.study}-{s.set_name}-{s.optimizer}-{s.seed_index}"
            futures[client.submit(run_in_child, str(root), s.as_dict(), session, key=key,
                                  pure=False)] = s  # fmt: skip
        for fut in dask_completed(futures):
            spec = futures[fut]
            try:
                yield spec, fut.result()
            except Exception as exc:  # the task itself failed (worker lost...)
                yield spec, {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
