"""Book chapter 6 (Blachuta & Grygiel): sampled-data PID with anti-aliasing filters against
the minimum-variance LQG benchmark; reproduces Table 2. Entry point :func:`reproduce`."""

__all__ = ["reproduce"]


def __getattr__(name: str):
    # on first use: the registry imports this folder for its entry.py, and .study pulls in
    # scipy.signal, pandas and matplotlib (`looplab list` and `reproduce --help` need none)
    if name == "reproduce":
        from .study import reproduce

        return reproduce
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
