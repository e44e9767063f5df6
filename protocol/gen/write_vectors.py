"""Test-vector writer (filled in step 3)."""
from pathlib import Path


def emit(root: Path) -> dict[str, str]:
    return {}
