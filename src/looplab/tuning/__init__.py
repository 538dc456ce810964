"""Controller tuning: robust gains over noise and parameter uncertainty (:mod:`.robust`)."""

from .robust import tune, uncertainty_set

__all__ = ["tune", "uncertainty_set"]
