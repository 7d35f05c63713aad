"""Make the benchmark helpers beside the scripts (scripts/benchlib*.py) importable in tests."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scripts"))
