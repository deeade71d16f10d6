"""Stage 4: figures, tables and the report, read from traces only (issue 5)."""
