"""The base of every settings model: study sections and plugin parameters alike."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

__all__ = ["Settings"]


class Settings(BaseModel):
    """A validated, frozen settings model: unknown keys and non-finite numbers are errors.

    A default lives once, in the model that owns the setting; code that needs the
    settings takes the model whole.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
