"""Stage 3: ask/tell optimizer plugins and the study runner (issue 4)."""
