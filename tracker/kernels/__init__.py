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
