"""The chapter-10 kernel (hfpid_step) over short error sequences against the chapter's equations
written here in numpy, with the fuzzy maps F (Table 1) and G (Table 2) computed by scikit-fuzzy
from the tables typed from the seed text (shared/seeds/001_fa4f4cf2394485ed.txt, ch. 10; the
digest is shared/notes/book-ch10-11.md) and the sets the module docstring assumes (evenly
spaced triangles on [-1, 1], universes sampled every 0.01, scales e_span, de_span, u_span,
mu_span). Fast enough to rerun for every mutant of controllers/hybrid_fuzzy_pid.py.

    e(k) = y_m - y_p, De = e(k) - e(k-1)                                Eqs. 9-10, 18-19
    mu = G[e, De]  (0 off, 0 where no rule of the sparse Table 2 fires)  Eqs. 11, 20
    e' = e + mu, De' = e'(k) - e'(k-1)                                   Eqs. 13-14, 22-23
    pid-eq8:     u = K_P e + K_I sum e + K_D De                          Eq. 8
    precomp-pid: u = u(k-1) + K_P De' + K_I e' + K_D (De'(k) - De'(k-1))  Eq. 15
    hybrid:      |e'| > e_0: u = K_1 (y_m + mu) + F[e', De'] (Eq. 24), else Eq. 15
"""

from __future__ import annotations

import numpy as np
import pytest

from looplab.controllers import hybrid_fuzzy_pid as H
from looplab.engine.frame import F_R, F_Y, N_FRAME
from looplab.engine.system import SystemPlant

fuzz = pytest.importorskip("skfuzzy")
from skfuzzy import control as ctrl  # noqa: E402

# Table 1 and Table 2 as test_ch10_tenpercent typed them from the seed text (one copy)
from test_ch10_tenpercent import SEED_TABLE1, SEED_TABLE2  # noqa: E402

L5 = ["NB", "N", "Z", "P", "PB"]
L7 = ["NB", "NM", "NS", "ZO", "PS", "PM", "PB"]
GRID = np.linspace(-1.0, 1.0, 201)  # step 0.01


def _rows(text):
    return [line.split() for line in text.strip().splitlines()]


def _tri_params(labels):
    n = len(labels)
    c = np.linspace(-1.0, 1.0, n)
    return {lab: [c[max(i - 1, 0)], c[i], c[min(i + 1, n - 1)]] for i, lab in enumerate(labels)}


class _Map:
    """A two-input max-min centroid map from a typed table, in scikit-fuzzy (scaled units)."""

    def __init__(self, labels, table, empty_as_zo=False):
        self.tri = _tri_params(labels)
        # the inputs' universes hold every corner: scikit-fuzzy interpolates an input's terms on
        # them, the kernel takes the triangles' formula (fuzzify="exact")
        ug = np.union1d(GRID, np.linspace(-1.0, 1.0, len(labels)))
        a = ctrl.Antecedent(ug, "e")
        b = ctrl.Antecedent(ug, "de")
        out = ctrl.Consequent(GRID, "out", defuzzify_method="centroid")
        for lab, prm in self.tri.items():
            a[lab] = fuzz.trimf(ug, prm)
            b[lab] = fuzz.trimf(ug, prm)
        self.cells = []
        for i, row in enumerate(table):
            for j, cell in enumerate(row):
                if cell == ".":
                    if not empty_as_zo:
                        continue
                    cell = "ZO"
                self.cells.append((labels[i], labels[j], cell))
        for lab in {c for _, _, c in self.cells}:
            out[lab] = fuzz.trimf(GRID, self.tri[lab])
        rules = [ctrl.Rule(a[i] & b[j], out[c]) for i, j, c in self.cells]
        self.system = ctrl.ControlSystem(rules)
        self.seen = {}

    def __call__(self, xe, xd):
        """The map at scaled inputs (arrays); 0 where no rule fires."""
        xe = np.clip(np.asarray(xe, float), -1, 1)
        xd = np.clip(np.asarray(xd, float), -1, 1)
        key = (xe.tobytes(), xd.tobytes())
        if key not in self.seen:  # the cases share their inputs: scikit-fuzzy once per sequence
            self.seen[key] = self._compute(xe, xd)
        return self.seen[key].copy()

    def _compute(self, xe, xd):
        fires = np.zeros(xe.shape, bool)
        for i, j, _ in self.cells:
            fires |= (fuzz.trimf(xe, self.tri[i]) > 0) & (fuzz.trimf(xd, self.tri[j]) > 0)
        res = np.zeros(xe.shape)
        if fires.any():
            sim = ctrl.ControlSystemSimulation(self.system, clip_to_bounds=True, cache=False)
            sim.input["e"] = xe[fires]
            sim.input["de"] = xd[fires]
            sim.compute()
            res[fires] = sim.output["out"]
        return res


F1 = _Map(L5, _rows(SEED_TABLE1))
G2 = _Map(L7, _rows(SEED_TABLE2))
G2_ZERO = _Map(L7, _rows(SEED_TABLE2), empty_as_zo=True)


def _plant(nu=1, ny=1, u_min=(-10.0,), u_max=(10.0,)):
    def deriv(x, uc, w, p, dx):
        dx[0] = 0.0

    def out(x, uc, p, y):
        y[:] = 0.0

    return SystemPlant(
        deriv,
        out,
        np.zeros(1),
        np.zeros(1),
        states=("x",),
        inputs=tuple(f"u{j}" for j in range(nu)),
        outputs=tuple(f"y{j}" for j in range(ny)),
        u_min=tuple(u_min) + (-10.0,) * (nu - 1),
        u_max=tuple(u_max) + (10.0,) * (nu - 1),
    )


def _run(ctrl_, r, y, out=0, ny=1, nu=1):
    """The controller's commands u[0] (and the whole u of each period) for references r and measurements y."""
    s = ctrl_.state0.copy()
    fr = np.zeros((N_FRAME, ny))
    u = np.full(nu, 99.0)
    got, flc, mus = [], [], []
    for rk, yk in zip(r, y):
        fr[F_R, :] = 123.0  # the other outputs' rows: not the loop's
        fr[F_Y, :] = -77.0
        fr[F_R, out] = rk
        fr[F_Y, out] = yk
        ctrl_.step(s, ctrl_.params, fr, u)
        assert np.all(u[1:] == 0.0)  # one loop: the other inputs get 0
        got.append(u[0])
        flc.append(s[H.S.flc])
        mus.append(s[H.S.mu])
    return np.array(got), np.array(flc), np.array(mus)


def _reference(
    form,
    r,
    y,
    kp,
    ki,
    kd,
    k1=0.93,
    e0=0.92,
    pre=True,
    ff=True,
    bumpless=False,
    switch_e=False,
    zero=False,
    lo=-10.0,
    hi=10.0,
    e_span=4.0,
    de_span=0.01,
    u_span=10.0,
    mu_span=1.0,
):
    """The equations of the module docstring, from rest."""
    r = np.asarray(r, float)
    e = r - np.asarray(y, float)
    de = np.diff(np.concatenate([[0.0], e]))
    g = G2_ZERO if zero else G2
    mu = mu_span * g(e / e_span, de / de_span) if (pre and form != "pid-eq8") else np.zeros_like(e)
    ep = e + mu
    dep = np.diff(np.concatenate([[0.0], ep]))
    ddep = np.diff(np.concatenate([[0.0], dep]))
    f = u_span * F1(ep / e_span, dep / de_span)
    u, used_flc = [], []
    up = 0.0
    total = 0.0
    for k in range(e.size):
        if form == "pid-eq8":
            total += e[k]
            u.append(min(max(kp * e[k] + ki * total + kd * de[k], lo), hi))
            used_flc.append(0.0)
            continue
        big = abs(e[k]) if switch_e else abs(ep[k])
        if form == "hybrid-fuzzy-pid" and big > e0:
            v = min(max((k1 * (r[k] + mu[k]) if ff else 0.0) + f[k], lo), hi)
            if bumpless:
                up = v
            u.append(v)
            used_flc.append(1.0)
            continue
        v = min(max(up + kp * dep[k] + ki * ep[k] + kd * ddep[k], lo), hi)
        up = v
        u.append(v)
        used_flc.append(0.0)
    return np.array(u), np.array(used_flc), mu


# an error that sweeps small and large values (Table 2's NB to PB rows), slowly (De inside its
# universe) and in jumps
R1 = np.array(
    [
        1.2,
        1.2,
        1.2,
        1.204,
        1.208,
        1.212,
        -0.3,
        -0.3,
        3.0,
        3.0,
        -3.0,
        -3.0,
        0.9,
        0.93,
        0.95,
        0.5,
        0.2,
        0.197,
        0.194,
        0.191,
    ]
)
Y1 = 0.1 * np.sin(0.3 * np.arange(R1.size)) * (np.arange(R1.size) < 6)


@pytest.mark.parametrize(
    "form, kw",
    [
        ("pid-eq8", dict(kp=5.6, ki=0.3, kd=1.7)),
        ("precomp-pid", dict(kp=5.6, ki=0.3, kd=0.8)),
        ("precomp-pid", dict(kp=4.0, ki=0.1, kd=0.5, precompensate=False)),
        ("precomp-pid", dict(kp=5.6, ki=0.2, kd=0.4, empty="zero")),
        ("hybrid-fuzzy-pid", dict(kp=5.6, ki=0.2, kd=0.3)),
        ("hybrid-fuzzy-pid", dict(kp=5.6, ki=0.2, kd=0.3, switch="bumpless")),
        ("hybrid-fuzzy-pid", dict(kp=4.0, ki=0.1, kd=0.0, switch_on="e", feedforward="none", k1=0.5, e0=0.6)),
        ("hybrid-fuzzy-pid", dict(kp=5.6, ki=0.1, kd=0.2, precompensate=False, e_span=3.0, de_span=0.02, u_span=8.0)),
        ("hybrid-fuzzy-pid", dict(kp=5.6, ki=0.1, kd=0.2, mu_span=0.5, empty="zero", switch="bumpless")),
    ],
)
def test_each_form_is_its_equations(form, kw):
    prm = H.HybridFuzzyPIDParams(**kw)
    got, flc, mu = _run(H.hybrid_fuzzy_pid(prm, 0.005, _plant(), form), R1, Y1)
    ref_kw = dict(
        kp=prm.kp,
        ki=prm.ki,
        kd=prm.kd,
        k1=prm.k1,
        e0=prm.e0,
        pre=prm.precompensate,
        ff=prm.feedforward == "reference",
        bumpless=prm.switch == "bumpless",
        switch_e=prm.switch_on == "e",
        zero=prm.empty == "zero",
        e_span=prm.e_span,
        de_span=prm.de_span,
        u_span=prm.u_span,
        mu_span=prm.mu_span,
    )
    want, want_flc, want_mu = _reference(form, R1, Y1, **ref_kw)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    if form != "pid-eq8":
        np.testing.assert_allclose(mu, want_mu, rtol=0, atol=1e-10)
        assert np.array_equal(flc, want_flc)
    # the sequence reaches a limit, both branches and a nonzero correction
    assert np.abs(got).max() == 10.0
    if form == "hybrid-fuzzy-pid":
        assert 0 < want_flc.sum() < want_flc.size
    if prm.precompensate and form != "pid-eq8":
        assert np.abs(want_mu).max() > 0.05


def test_the_loop_reads_its_output_and_drives_input_0_within_the_plant_limits():
    prm = H.HybridFuzzyPIDParams(output=1)
    plant = _plant(nu=3, ny=2, u_min=(-4.0,), u_max=(6.0,))
    c = H.hybrid_fuzzy_pid(prm, 0.01, plant, "hybrid-fuzzy-pid")
    got, _, _ = _run(c, R1, Y1, out=1, ny=2, nu=3)
    want, _, _ = _reference("hybrid-fuzzy-pid", R1, Y1, kp=5.6, ki=0.02, kd=0.0, lo=-4.0, hi=6.0)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    assert got.min() == -4.0 and got.max() == 6.0
    assert c.info["loop"] == "y1 -> u0"
    assert c.Ts == 0.01 and c.name == "hybrid-fuzzy-pid"


def test_unbounded_commands_are_not_clipped():
    plant = _plant(u_min=(-np.inf,), u_max=(np.inf,))
    prm = H.HybridFuzzyPIDParams(kp=50.0, ki=3.0, precompensate=False)
    got, _, _ = _run(H.hybrid_fuzzy_pid(prm, 0.005, plant, "pid-eq8"), R1, Y1)
    want, _, _ = _reference("pid-eq8", R1, Y1, kp=50.0, ki=3.0, kd=0.0, lo=-np.inf, hi=np.inf)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    assert np.abs(got).max() > 100.0


def test_the_state_starts_from_rest_and_is_traced_by_name():
    c = H.hybrid_fuzzy_pid(H.HybridFuzzyPIDParams(), 0.005, _plant(), "precomp-pid")
    assert c.traced == ("on", "e_prev", "e_pc_prev", "de_pc_prev", "sum_e", "u_pid_prev", "mu", "flc")
    assert np.all(c.state0 == 0.0)
    s = c.state0.copy()
    fr = np.zeros((N_FRAME, 1))
    fr[F_R, 0], fr[F_Y, 0] = 0.5, 0.1
    u = np.zeros(1)
    c.step(s, c.params, fr, u)
    assert s[H.S.on] == 1.0 and s[H.S.ep] == pytest.approx(0.4, rel=1e-15)
    mu = G2(np.array([0.1]), np.array([1.0]))[0]  # e = 0.4, De = 0.4: De / 0.01 clipped to 1
    assert s[H.S.mu] == pytest.approx(mu, abs=1e-10)
    assert s[H.S.epp] == pytest.approx(0.4 + mu, rel=1e-12) and s[H.S.dep] == pytest.approx(0.4 + mu, rel=1e-12)
    assert s[H.S.up] == u[0] == pytest.approx(5.6 * (0.4 + mu) + 0.02 * (0.4 + mu), rel=1e-12)
    p8 = H.hybrid_fuzzy_pid(H.HybridFuzzyPIDParams(), 0.005, _plant(), "pid-eq8")
    s = p8.state0.copy()
    p8.step(s, p8.params, fr, u)
    assert s[H.S.sum] == pytest.approx(0.4, rel=1e-15) and s[H.S.on] == 1.0


def test_info_names_the_settings():
    c = H.hybrid_fuzzy_pid(H.HybridFuzzyPIDParams(switch="bumpless", empty="zero"), 0.005, _plant(), "precomp-pid")
    assert c.info == {
        "loop": "y0 -> u0",
        "form": "precomp-pid",
        "kp": 5.6,
        "ki": 0.02,
        "kd": 0.0,
        "k1": 0.93,
        "e0": 0.92,
        "precompensate": True,
        "feedforward": "reference",
        "switch": "bumpless",
        "empty": "zero",
    }
    assert H.hybrid_fuzzy_pid(H.HybridFuzzyPIDParams(), 0.005, _plant(), "pid-eq8").info["precompensate"] is False


def test_the_registered_controllers_build_their_forms():

    plant = _plant()
    prm = H.HybridFuzzyPIDParams(kp=3.0, ki=0.2, kd=0.5)  # precompensate=True: pid-eq8 drops it
    for cls, form in ((H.HybridFuzzyPID, "hybrid-fuzzy-pid"), (H.PrecompPID, "precomp-pid"), (H.PIDEq8, "pid-eq8")):
        c = cls().build(prm, plant, 0.005)
        assert c.name == form
        got, _, _ = _run(c, R1, Y1)
        want, _, _ = _reference(form, R1, Y1, kp=3.0, ki=0.2, kd=0.5)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    assert H.PIDEq8().build(prm, plant, 0.005).info["precompensate"] is False


@pytest.mark.parametrize(
    ("Ts", "message"),
    [
        (0.0, r"^Ts=0.0: must be > 0 s$"),
        (-0.005, r"^Ts=-0.005: must be > 0 s$"),
        (float("inf"), r"^Ts=inf: must be > 0 s$"),
        ("0.005", r"^Ts='0.005': must be > 0 s$"),
    ],
)
def test_a_bad_period_is_one_line(Ts, message):
    with pytest.raises(ValueError, match=message):
        H.hybrid_fuzzy_pid(H.HybridFuzzyPIDParams(), Ts, _plant())


@pytest.mark.parametrize("output", [-1, 2])
def test_a_bad_output_is_one_line(output):
    with pytest.raises(ValueError, match=rf"^output={output}: allowed 0..1 \(y0, y1\)$"):
        H.hybrid_fuzzy_pid(H.HybridFuzzyPIDParams(output=output), 0.005, _plant(ny=2))
    H.hybrid_fuzzy_pid(H.HybridFuzzyPIDParams(output=1), 1, _plant(ny=2))  # an int period and the last output


@pytest.mark.parametrize("model", [H.HybridFuzzyPID, H.PrecompPID, H.PIDEq8])
@pytest.mark.parametrize(("ny", "output", "allowed"), [(2, 3, r"0..1 \(y0, y1\)"), (1, 5, r"0..0 \(y0\)")])
def test_an_output_index_well_past_the_plant_is_refused(model, ny, output, allowed):
    """Not only the first index past the outputs: any index past them is refused, for each of
    the three registered forms (HybridFuzzyPIDParams.output: "index of the plant output the
    loop regulates")."""
    with pytest.raises(ValueError, match=rf"^output={output}: allowed {allowed}$"):
        model().build(H.HybridFuzzyPIDParams(output=output), _plant(ny=ny), 0.005)


def test_the_switch_is_strict_at_e0():
    """|e'| > e_0 selects the FLC (module docstring): at |e'| = e_0 exactly the PID acts."""
    prm = H.HybridFuzzyPIDParams(precompensate=False, e0=0.75)
    for r, flc in ((0.75, 0.0), (-0.75, 0.0), (0.7500000000000001, 1.0), (-0.7500000000000001, 1.0)):
        _, used, _ = _run(H.hybrid_fuzzy_pid(prm, 0.005, _plant(), "hybrid-fuzzy-pid"), [r], [0.0])
        assert used[0] == flc


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (dict(e0=-0.1), r"^e0=-0.1: must be a finite number >= 0$"),
        (dict(e_span=0.0), r"^e_span=0.0: must be a finite number > 0$"),
        (dict(de_span=-0.01), r"^de_span=-0.01: must be a finite number > 0$"),
        (dict(u_span=0.0), r"^u_span=0.0: must be a finite number > 0$"),
        (dict(mu_span=-1.0), r"^mu_span=-1.0: must be a finite number > 0$"),
    ],
)
def test_settings_out_of_range_are_one_line(kw, message):
    with pytest.raises(ValueError, match=message):
        H.HybridFuzzyPIDParams(**kw)


def test_settings_at_their_edges_are_accepted():
    p = H.HybridFuzzyPIDParams(e0=0.0, e_span=0.5, de_span=0.001, u_span=0.25, mu_span=0.125)
    assert (p.e0, p.e_span, p.de_span, p.u_span, p.mu_span) == (0.0, 0.5, 0.001, 0.25, 0.125)
    # the assumed defaults of the docstring (docs/ch10.md)
    d = H.HybridFuzzyPIDParams()
    assert (d.ki, d.kd, d.e_span, d.de_span, d.u_span, d.mu_span) == (0.02, 0.0, 4.0, 0.01, 10.0, 1.0)
    assert (d.precompensate, d.feedforward, d.switch, d.switch_on, d.empty, d.output) == (
        True,
        "reference",
        "own",
        "e'",
        "no-rule",
        0,
    )
