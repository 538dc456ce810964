"""Controller tuning: robust gains over noise and parameter uncertainty (:mod:`.robust`)."""

from .robust import tune_plant, uncertainty_set

__all__ = ["tune_plant", "uncertainty_set"]
