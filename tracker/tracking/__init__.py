"""The tracking algorithm and its scoring: start fit, per-frame tracking, the loss of a
skeleton (Eq. 3, Eq. 4) and its evaluation against ground truth."""
