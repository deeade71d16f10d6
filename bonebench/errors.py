"""One exception root for the project.

Each error is also a ``ValueError`` (or ``OSError``), so a caller can catch either the
standard class or ours (the pattern of nevergrad's and Optuna's error modules).
"""


class BonebenchError(Exception):
    """Root of every error bonebench raises on purpose."""


class TemplateError(BonebenchError, ValueError):
    """A skeleton template file is malformed; the message names the file and segment."""


class RecordingError(BonebenchError, ValueError):
    """A recording file is missing, truncated or not what it claims; names the file."""
