"""A compile that is about to start says so, once, on a terminal; a cached binding says nothing."""

from __future__ import annotations

import pytest

from looplab.core import kernel as K


@K.kernel
def _twice(x):
    return 2.0 * x


@K.kernel
def _apply(f, x):
    return f(x) + 1.0


@pytest.fixture
def notices(monkeypatch, tmp_path):
    seen = []
    monkeypatch.setenv("LOOPLAB_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("LOOPLAB_NUMBA_CACHE", "1")
    monkeypatch.setattr(K, "COMPILE_NOTICE", seen.append)
    monkeypatch.setattr(K, "_NOTICED", [False])
    return seen


def test_a_first_compile_is_announced_once_and_a_cached_one_not(notices):
    kw = {"f": _twice}
    fn = K.bound(_apply, "numba", **kw)
    assert not K.is_cached(_apply, kw)
    K.announce_compile(_apply, kw, "the test loop")
    K.announce_compile(_apply, kw, "the test loop")  # the same wait: no second line
    assert notices == ["compiling the test loop (first run only, usually 10-40 s on 2 cores; cached for the next runs)"]
    assert fn(3.0) == 7.0  # compiles, and numba writes its cache
    assert K.is_cached(_apply, kw)
    K._NOTICED[0] = False
    K.announce_compile(_apply, kw, "the test loop")
    assert len(notices) == 1  # loaded from the cache: nothing to say


def test_silent_without_a_terminal(monkeypatch):
    monkeypatch.setattr(K, "COMPILE_NOTICE", None)
    K.announce_compile(_apply, {"f": _twice}, "x")  # no hook: nothing, no error
