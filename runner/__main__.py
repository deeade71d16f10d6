"""``python -m runner RESULTS_ROOT SPEC_JSON``: execute one run in this interpreter.

The scheduler starts every run this way. Starting ``runner.execute`` itself with ``-m``
would import that module twice (once through the package, once as ``__main__``), which
Python warns about in every run's log."""

import sys

from runner.execute import main

sys.exit(main())
