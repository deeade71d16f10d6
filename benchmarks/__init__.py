"""Stage 2: the tracker as a black box behind one benchmark interface (issue 4)."""
