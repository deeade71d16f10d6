"""tracker.kernels.geometry: which surface and which side a point is on."""

from __future__ import annotations

import numpy as np


def test_a_point_below_a_knee_is_on_the_shank_not_on_the_thighs_cap():
    """Thigh from (0,0,1) down to the knee at the origin, 8 cm thick; shank on down, 4 cm
    thick. A point 3 cm below the knee and 6.5 cm out (a shank marker the tracked pose
    has 2.5 cm off the shank's side) is 0.8 cm from the thigh's capsule cap, so the
    capsule names it for the thigh; past the thigh's end it is 3.4 cm from the rim, so
    the side names it for the shank."""
    from tracker.kernels.geometry import best_surface, nearest_side

    start = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
    end = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -0.5]])
    widths = np.array([0.08, 0.04])
    z = np.array([0.065, 0.0, -0.03])
    assert best_surface(z, start, end, widths)[0] == 0
    assert nearest_side(z, start, end, widths) == 1
    assert nearest_side(np.array([0.08, 0.0, 0.5]), start, end, widths) == 0
    assert nearest_side(np.array([0.04, 0.0, -0.4]), start, end, widths) == 1
