"""Writing a result as JSON without overwriting a user's file unasked."""

from __future__ import annotations

import json
from pathlib import Path

from gull_env.core.checks import refuse_overwrite

__all__ = ["write_json"]


def write_json(result: dict, out: str | Path, force: bool = False) -> Path:
    """Write ``result`` to ``out`` (parents created); an existing file needs ``force``."""
    out = Path(out)
    refuse_overwrite(out, force)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    return out
