"""bonebench: bone parameter estimation for skeleton tracking as a benchmark suite.

The distribution's own package holds only what every stage shares (the exception
root) and the command line, which dispatches to the stages:
recording -> ``tracker`` -> ``benchmarks`` -> ``optimizers`` -> runner -> ``analysis``.
"""

from bonebench.errors import BonebenchError, RecordingError, TemplateError

__version__ = "0.1.0"
__all__ = ["BonebenchError", "RecordingError", "TemplateError", "__version__"]
