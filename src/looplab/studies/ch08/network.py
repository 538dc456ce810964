"""The chapter's surrogate (Sect. 5, Eqs. 11-18 as corrected in the digest): a 5-5-7-1
feed-forward network, tanh in both hidden layers (Eq. 14/16: ``2 / (1 + e^{-2x}) - 1`` is
``tanh x``), a linear output with bias, 80 parameters, trained by scaled conjugate gradient
(:mod:`looplab.tuning.scg`) on the squared error of Eq. 18 summed over the patterns (halved
and divided by their number: the same minimiser).

The chapter implies normalisation ("normalized criterion", Fig. 15) without giving it. Ours
(a reading): each input mapped linearly to [-1, 1] over the training set's range, the target
``log10 C`` (C spans four decades) standardised to zero mean and unit variance.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from ...tuning.scg import scg

LAYERS = (5, 5, 7, 1)


def n_weights(layers=LAYERS) -> int:
    return sum((a + 1) * b for a, b in pairwise(layers))


def unpack(theta: np.ndarray, layers=LAYERS) -> list:
    out, i = [], 0
    for a, b in pairwise(layers):
        W = theta[i : i + a * b].reshape(a, b)
        i += a * b
        c = theta[i : i + b]
        i += b
        out.append((W, c))
    return out


def forward(theta: np.ndarray, X: np.ndarray, layers=LAYERS) -> np.ndarray:
    h = X
    wb = unpack(theta, layers)
    for k, (W, c) in enumerate(wb):
        h = h @ W + c
        if k < len(wb) - 1:
            h = np.tanh(h)
    return h[:, 0]


def loss_and_grad(theta: np.ndarray, X: np.ndarray, y: np.ndarray, layers=LAYERS) -> tuple[float, np.ndarray]:
    """``E = sum (y_hat - y)^2 / (2 N)`` and its gradient by back-propagation."""
    wb = unpack(theta, layers)
    acts = [X]
    h = X
    for k, (W, c) in enumerate(wb):
        h = h @ W + c
        if k < len(wb) - 1:
            h = np.tanh(h)
        acts.append(h)
    n = X.shape[0]
    err = acts[-1][:, 0] - y
    loss = 0.5 * float(err @ err) / n
    grads = []
    d = err[:, None] / n
    for k in range(len(wb) - 1, -1, -1):
        W, _ = wb[k]
        grads.append((acts[k].T @ d, d.sum(axis=0)))
        if k > 0:
            d = (d @ W.T) * (1.0 - acts[k] ** 2)
    g = np.concatenate([np.concatenate([gw.ravel(), gc]) for gw, gc in reversed(grads)])
    return loss, g


@dataclass(frozen=True)
class Scaling:
    lo: np.ndarray
    hi: np.ndarray
    mean: float
    std: float

    @classmethod
    def fit(cls, X: np.ndarray, C: np.ndarray) -> Scaling:
        t = np.log10(C)
        return cls(X.min(axis=0), X.max(axis=0), float(t.mean()), float(t.std()))

    def inputs(self, X: np.ndarray) -> np.ndarray:
        span = np.where(self.hi > self.lo, self.hi - self.lo, 1.0)
        return 2.0 * (X - self.lo) / span - 1.0

    def target(self, C: np.ndarray) -> np.ndarray:
        return (np.log10(C) - self.mean) / self.std

    def criterion(self, t: np.ndarray) -> np.ndarray:
        return 10.0 ** (t * self.std + self.mean)


@dataclass(frozen=True)
class Surrogate:
    theta: np.ndarray
    scaling: Scaling
    result: object

    def predict_target(self, X: np.ndarray) -> np.ndarray:
        return forward(self.theta, self.scaling.inputs(np.asarray(X, dtype=float)))

    def predict(self, X: np.ndarray) -> np.ndarray:
        """The criterion C the network predicts at the raw inputs ``X`` (N, 5)."""
        return self.scaling.criterion(self.predict_target(X))


def train(X: np.ndarray, C: np.ndarray, seed: int = 0, maxiter: int = 3000) -> Surrogate:
    """SCG from weights drawn uniformly in +-1/sqrt(fan-in) (seeded: the chapter prints none)."""
    sc = Scaling.fit(X, C)
    Xs, ys = sc.inputs(X), sc.target(C)
    rng = np.random.default_rng(seed)
    parts = []
    for a, b in pairwise(LAYERS):
        lim = 1.0 / np.sqrt(a)
        parts += [rng.uniform(-lim, lim, a * b), rng.uniform(-lim, lim, b)]
    theta0 = np.concatenate(parts)
    cache: dict = {}

    def f(th):
        key = th.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = loss_and_grad(th, Xs, ys)
        return cache[key][0]

    def g(th):
        f(th)
        return cache[th.tobytes()][1]

    res = scg(f, theta0, g, maxiter=maxiter, gtol=1e-9)
    return Surrogate(res.x, sc, res)


def nmse_r(pred: np.ndarray, true: np.ndarray) -> tuple[float, float]:
    """Normalised mean squared error (MSE over the variance of ``true``) and Pearson's r."""
    pred, true = np.asarray(pred, float), np.asarray(true, float)
    nmse = float(np.mean((pred - true) ** 2) / np.var(true))
    r = float(np.corrcoef(pred, true)[0, 1])
    return nmse, r
