"""Experiments that orchestrate the stages for measurement, not for users' results:
speed and landscape benchmarks (``bonebench bench``) and the real-data validation
(``bonebench validate-real``). Nothing in the stages imports this package."""
