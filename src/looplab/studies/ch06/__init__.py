"""Book chapter 6 (Blachuta & Grygiel): sampled-data PID with anti-aliasing filters against
the minimum-variance LQG benchmark; reproduces Table 2. Entry point :func:`reproduce`."""

from .study import reproduce

__all__ = ["reproduce"]
