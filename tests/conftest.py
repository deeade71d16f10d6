"""Shared fixtures: the project's paths, real-data location, small synthetic recordings and
their ground-truth tracking (built once per session); a map over both cores for the few
slow checks; the code blocks of a documentation page; pytest's ``pytester`` (tests that
run a test file, as a plugin's author would); and the kernels compiled in the background
while the tests that never track run first."""

import multiprocessing
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from functools import cache
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent  # the project
DATA = TESTS / "data"  # files the tests read
REAL_DATA = ROOT.parent / "shared" / "data" / "real"

pytest_plugins = ["pytester"]


def python_blocks(page: Path) -> list[str]:
    """The Python code blocks of a Markdown page, in order, as written."""
    return [block.split("```", 1)[0] for block in page.read_text().split("```python\n")[1:]]


@pytest.fixture(scope="session")
def real_data() -> Path:
    if not REAL_DATA.is_dir():
        pytest.skip(f"real C3D recordings not found at {REAL_DATA}")
    return REAL_DATA


@cache
def _default(dataset: str, index: int):
    from tracker.synthetic.simulate import simulate_recording

    return simulate_recording(dataset, index, "default", seed=0)


@pytest.fixture(scope="session")
def default_recording():
    """``default_recording(dataset, index)``: a default-profile recording of seed 0 (about
    20 s at 100 Hz), simulated once per session; tests must not modify it."""
    return _default


@cache
def _tracked_default(dataset: str, index: int):
    from tracker.tracking.track import track

    rec = _default(dataset, index)
    return track(rec, rec.truth.skeleton())


@pytest.fixture(scope="session")
def tracked_default():
    """``tracked_default(dataset, index)``: ``default_recording(dataset, index)`` tracked
    with its true skeleton, once per session (the tracker is deterministic, so every test
    that needs it shares one result); tests must not modify it."""
    return _tracked_default


@pytest.fixture(scope="session")
def sheep_recording():
    return _default("sheep", 0)


@pytest.fixture(scope="session")
def human_recordings():
    return [_default(ds, 0) for ds in ("female", "male")]


ONE_THREAD = {v: "1" for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
# what every xdist worker starts with (`make test` runs `pytest -n 2`): one BLAS thread each,
# as two workers share two cores, and one hash seed, so that SMAC's traces repeat
XDIST_WORKER_ENV = {**ONE_THREAD, "PYTHONHASHSEED": "0"}


def map_on_both_cores(fn, items, env: dict[str, str] | None = None) -> list:
    """``[fn(x) for x in items]``, with both cores of the 2-core machine on it, in items'
    order, for the slowest checks. Under pytest-xdist the other worker keeps the second
    core busy, so a worker whose environment already is ``env`` maps in its own process
    (spawning two fresh interpreters costs about 3 s of CPU each, for imports and the
    kernels' cache). Otherwise two spawned worker processes map it, with ``env`` set for
    them only (SMAC's trace depends on PYTHONHASHSEED, read when an interpreter starts),
    each keeping to one BLAS thread so that they do not fight over the two cores."""
    env = {**ONE_THREAD, **(env or {})}
    if os.environ.get("PYTEST_XDIST_WORKER") and env.items() <= os.environ.items():
        return [fn(x) for x in items]
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(2, mp_context=ctx) as pool:
            return list(pool.map(fn, items, chunksize=max(1, len(items) // 8)))
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


# On a fresh clone numba compiles the tracker's kernels once (about 100 s on one core here)
# into their cache; every later process loads them in a second or two. So one background
# process compiles them at the start of the session while the modules below, which never
# track, run first; every other test waits until it has written its status file (by then
# it is done). Under pytest-xdist the controller starts it before the workers exist (they
# inherit the status file's path), so the workers do not compile the same kernels twice.
NEVER_TRACK = ("tests/integration/test_optimization.py", "tests/unit/optimizers/")
WARM_UP_STATUS = "BONEBENCH_TEST_WARM_UP"  # environment variable: the status file's path
_WARM_UP = (
    "import sys, traceback\n"
    "try:\n"
    "    from tracker.synthetic.simulate import simulate_recording\n"
    "    from tracker.tracking.track import track\n"
    "    rec = simulate_recording('tiny', 0, 'small', 0)\n"
    "    track(rec, rec.truth.skeleton())\n"
    "    track(rec, rec.truth.skeleton(), oracle=True)\n"
    "    status = 'ok'\n"
    "except BaseException:\n"
    "    status = traceback.format_exc()\n"
    "open(sys.argv[1] + '.part', 'w').write(status)\n"
    "import os; os.replace(sys.argv[1] + '.part', sys.argv[1])\n"
)
WARM_UP_TIMEOUT = 1800.0  # s: far beyond the compile's 100 s on one core
_compiling: list[subprocess.Popen] = []
_compiled: list[bool] = []  # [True] once this process has seen the status "ok"


def _is_xdist_worker(config) -> bool:
    return hasattr(config, "workerinput")


def _start_warm_up() -> None:
    """Compile the kernels in a background process; its status file is named by the
    environment variable :data:`WARM_UP_STATUS` (inherited by xdist's workers)."""
    status = Path(tempfile.mkdtemp(prefix="bonebench-warm-up-")) / "status"
    os.environ[WARM_UP_STATUS] = str(status)
    _compiling.append(subprocess.Popen([sys.executable, "-c", _WARM_UP, str(status)], cwd=ROOT))


def pytest_configure(config):
    if _is_xdist_worker(config):
        return
    if getattr(config.option, "numprocesses", None):  # the controller of an xdist session
        os.environ.update(XDIST_WORKER_ENV)
        _start_warm_up()


def pytest_unconfigure(config):
    for process in _compiling:  # not needed after all (only tests that never track ran)
        process.kill()
        process.wait()
    if not _is_xdist_worker(config) and WARM_UP_STATUS in os.environ:
        shutil.rmtree(Path(os.environ.pop(WARM_UP_STATUS)).parent, ignore_errors=True)


def _never_tracks(item) -> bool:
    path = item.path.resolve().relative_to(ROOT).as_posix()
    return path.startswith(NEVER_TRACK)


def pytest_collection_modifyitems(session, config, items):
    items.sort(key=lambda item: not _never_tracks(item))  # stable: otherwise in order
    if WARM_UP_STATUS not in os.environ and not all(_never_tracks(item) for item in items):
        _start_warm_up()  # a session without xdist


def _wait_for_warm_up() -> None:
    if _compiled:
        return
    status, waited = Path(os.environ[WARM_UP_STATUS]), 0.0
    while not status.exists():
        if waited > WARM_UP_TIMEOUT:
            pytest.fail(f"the kernels' background compile wrote no {status} in {waited:.0f} s")
        time.sleep(0.2)
        waited += 0.2
    text = status.read_text()
    if text != "ok":
        pytest.fail(f"compiling the tracker's kernels in the background failed:\n{text}")
    _compiled.append(True)


@pytest.fixture(autouse=True)
def _kernels_compiled(request):
    if WARM_UP_STATUS in os.environ and not _never_tracks(request.node):
        _wait_for_warm_up()
