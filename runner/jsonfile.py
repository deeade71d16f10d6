"""Write a JSON file atomically (a ``.part`` file, then a rename), so a reader or a killed
writer never leaves half a ``run.json``, ``result.json`` or signature behind."""

from __future__ import annotations

import json
import os
from pathlib import Path

__all__ = ["write_json"]


def write_json(path: Path, obj: dict) -> None:
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(json.dumps(obj, indent=1, sort_keys=True, default=str) + "\n")
    os.replace(tmp, path)
