"""The graph method's settings: one model per study section it reads (``sequences``,
``reduction``). Their defaults live here and nowhere else; the method takes them whole."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from geoslope.model.settings import Settings

__all__ = ["SequencesConfig", "ReductionConfig"]


class SequencesConfig(Settings):
    """How trial surfaces become edge sequences (the study's ``sequences`` section)."""

    band: float = Field(3.0, gt=0, description="search band half-width, in units of r_max")
    rattler_weight: float = Field(
        0.01, ge=0, lt=1, description="largest share of a sliding mass's weight that rattlers "
        "(touching no particle or wall) may carry; no force carries their weight, so a "
        "surface whose rattlers carry more is invalid")


class ReductionConfig(Settings):
    """The trial factors and load passing of the reduction (the study's ``reduction``
    section)."""

    start: float = Field(0.5, gt=0, description="first trial factor F0")
    step: float = Field(0.01, gt=0, description="ΔF of the coarse scan")
    stop: float = Field(5.0, gt=0, description="largest trial factor F_max")
    tolerance: float = Field(0.001, gt=0, description="bisection tolerance on FS")
    mode: Literal["progressive", "fixed-point"] = Field(
        "fixed-point", description="load passing: recomputed from E1 for the broken set "
        "(fixed-point: order-independent, FS monotone in the strengths), or edge by edge "
        "and kept (progressive: path-dependent)")

    @model_validator(mode="after")
    def _order(self) -> ReductionConfig:
        if self.stop <= self.start:
            raise ValueError(f"stop ({self.stop}) must be larger than start ({self.start})")
        return self
