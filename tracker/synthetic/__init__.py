"""The simulator: synthetic recordings with known ground truth (motion, markers on the
skin, cameras and occlusion, noise and ghosts), and the degradation of real recordings."""
