"""The compiled hot loops of the tracker and the simulator, all in this package, by job.

Plain array functions and namedtuple records of arrays (no objects), so numba compiles them
once and caches them on disk; everything around them is plain Python. Conventions:
quaternions are (w, x, y, z), unit length expected (normalised here anyway); segment arrays
are in topological order (a parent before its children), as
:class:`tracker.body.template.Template` guarantees.

- :mod:`~tracker.kernels.quaternion`: quaternions and the SO(3) exp / log maps
- :mod:`~tracker.kernels.kinematics`: forward kinematics, marker positions, increments
- :mod:`~tracker.kernels.geometry`: point / bone distances, cylinder surfaces (Eq. 7)
- :mod:`~tracker.kernels.visibility`: the simulator's camera visibility
- :mod:`~tracker.kernels.solve`: tree Cholesky, joint-limit cost, marker normal equations
- :mod:`~tracker.kernels.cloud`: the unlabeled cloud's cost and the start-frame fit
- :mod:`~tracker.kernels.pose`: the per-frame pose solves
- :mod:`~tracker.kernels.markers`: marker bookkeeping after each solve
- :mod:`~tracker.kernels.frame`: the per-frame drivers
"""

import hashlib as _hashlib
import os as _os
from pathlib import Path as _Path

from numba import njit as _njit

#: Decorator of the kernels that allocate nothing and return no array: compiled like the
#: others, but without numba's reference counting (its ``_nrt=False`` option). numba
#: counts every array argument up and down atomically at each call of a compiled function,
#: also where LLVM inlines the call; in the tree Cholesky's and the marker bookkeeping's
#: loops those counts were a fifth of tracking time. Such a kernel cannot allocate: an
#: ``np.empty`` in it, or a call of a kernel that returns an array, fails to compile.
no_refcount = _njit(cache=True, _nrt=False)


def drop_stale_cache(here: _Path = _Path(__file__).parent) -> None:
    """Delete numba's cached machine code of this package when any kernel's source changed.

    numba checks only a function's own file when it loads a cached function, yet a kernel
    carries the compiled code of the kernels it calls from other files: after an edit of
    ``markers.py`` alone, ``frame.py``'s cached frame loop would go on running the old
    bookkeeping, silently. So a digest of every kernel source is kept beside the cache,
    and a changed digest clears it (everything compiles once, about a minute). Only the
    default cache beside the sources is guarded (not a ``NUMBA_CACHE_DIR``)."""
    cache = here / "__pycache__"
    if _os.environ.get("NUMBA_CACHE_DIR") or not cache.is_dir():
        return
    digest = _hashlib.sha256()
    for path in sorted(here.glob("*.py")):
        digest.update(path.name.encode() + path.read_bytes())
    stamp = cache / "kernels-source.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for path in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
            path.unlink(missing_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:  # a read-only install: numba then caches elsewhere or not at all
        return


drop_stale_cache()
