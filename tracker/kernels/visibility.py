"""The simulator's camera visibility test."""

import numpy as np
from numba import njit

from tracker.kernels.geometry import point_segment_distance, segment_segment_distance


@njit(cache=True)
def count_seeing_cameras(
    pos, normal, seg, start, end, widths, cams, axes, cos_fov, max_range, min_facing, out
):
    """How many cameras see each marker: (T, M) counts into ``out``.

    A camera sees a marker when it lies in the camera's field of view and range, the skin
    around the marker faces the camera, and no bone cylinder other than the ones the marker
    sits inside lies between them.
    """
    n_t, n_m = pos.shape[0], pos.shape[1]
    n_c, n_s = cams.shape[0], start.shape[1]
    for t in range(n_t):
        for m in range(n_m):
            p = pos[t, m]
            nrm = normal[t, m]
            inside = np.zeros(n_s, dtype=np.bool_)
            for j in range(n_s):
                if j == seg[m] or point_segment_distance(p, start[t, j], end[t, j]) < widths[j]:
                    inside[j] = True
            count = 0
            for c in range(n_c):
                v = cams[c] - p
                dist = np.sqrt(v @ v)
                if dist > max_range or dist <= 0.0:
                    continue
                v = v / dist
                if -(v @ axes[c]) < cos_fov or v @ nrm < min_facing:
                    continue
                blocked = False
                for j in range(n_s):
                    if inside[j]:
                        continue
                    if segment_segment_distance(p, cams[c], start[t, j], end[t, j]) < widths[j]:
                        blocked = True
                        break
                if not blocked:
                    count += 1
            out[t, m] = count
