"""Path types for plugin configs: relative paths are taken relative to the study file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import AfterValidator, ValidationInfo

__all__ = ["InputFile", "StudyPath"]


def _resolve(v: Path, info: ValidationInfo) -> Path:
    base = (info.context or {}).get("base_dir")
    v = Path(v).expanduser()
    if base is not None and not v.is_absolute():
        v = Path(base) / v
    return v


def _existing(v: Path, info: ValidationInfo) -> Path:
    v = _resolve(v, info)
    if not v.is_file():
        raise ValueError(f"no such file: {v}")
    return v


StudyPath = Annotated[Path, AfterValidator(_resolve)]
"""A path, relative to the study file's folder unless absolute."""

InputFile = Annotated[Path, AfterValidator(_existing)]
"""An existing file, relative to the study file's folder unless absolute."""
