"""File formats: recordings (.npz, .c3d) in, labeled markers (.c3d), motion (.bvh) and
pictures out."""
