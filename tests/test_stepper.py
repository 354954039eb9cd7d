"""The fixed-step core: L-stability, steady states, order of convergence, momentum theory (docs/theory.md §2.6, 2.7,
12)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from inflow_core import stepper
from inflow_core.errors import InflowConfigError, InflowDimensionError
from inflow_core.model import MIN_MASS_FLOW, FiniteStateModel
from inflow_core.stepper import GAMMA_SDIRK, FixedStepCore

MODEL_SMALL = FiniteStateModel(6, 4)
MODEL_FULL = FiniteStateModel(12, 8)


def _run(core, tau_c, tau_s, steps, mu=0.0, lambda_f=0.0):
    for _ in range(steps):
        st = core.step(tau_c, tau_s, mu, lambda_f)
    return st


def test_sdirk_stability_function_is_l_stable():
    """R(z) = (1 + (1−2γ) z)/(1 − γ z)² for y' = λy... |R| <= 1 on the left half plane and R(−∞) = 0."""
    g = GAMMA_SDIRK

    def r(z):
        return (1 + (1 - 2 * g) * z) / (1 - g * z) ** 2

    z = -np.logspace(-3, 8, 200)[:, None] + 1j * np.linspace(-1e3, 1e3, 41)[None, :]
    assert np.all(np.abs(r(z)) <= 1 + 1e-12)
    assert abs(r(-1e12)) < 1e-11
    assert abs(r(-0.01) - math.exp(-0.01)) < 1e-6  # second order: error O(z³)


@pytest.mark.parametrize("omega_dt", [0.01, 0.3, 1.5, 6.0])
def test_no_growth_for_the_fastest_modes_of_12_8(omega_dt):
    """Linear mode, χ = 60°: the discrete amplification matrix of the frozen linear system, built by stepping unit
    vectors, has spectral radius < 1 for every step size (all modes decay; the fastest ones are damped by the
    L-stability of the scheme).  Its norm is not below 1 (about 200 at Ω·dt = 1.5): the NH coordinates are
    ill-conditioned (cond(M_NH) ≈ 4e6), so a transient growth of the state norm is a property of the coordinates,
    not of the scheme, and it appears at small steps too."""
    core = FixedStepCore(MODEL_FULL, omega_dt, mode="linear", skew_rad=math.radians(60))
    n = MODEL_FULL.cos.size
    amp = np.empty((n, n))
    zero_c, zero_s = np.zeros(n), np.zeros(MODEL_FULL.sin.size)
    for k in range(n):
        core.state.alpha_c = np.eye(n)[k]
        core.state.alpha_s = zero_s.copy()
        core.state.lambda_m_prev = None
        amp[:, k] = core.step(zero_c, zero_s).alpha_c
    rho = max(abs(np.linalg.eigvals(amp)))
    assert rho < 1.0
    if omega_dt >= 1.5:  # the stiff high harmonics are damped hard, not merely bounded
        lam = np.linalg.eigvals(np.linalg.solve(MODEL_FULL.cos.M_NH, MODEL_FULL.cos.D @ np.linalg.solve(
            MODEL_FULL.cos.influence(math.tan(math.radians(30))), MODEL_FULL.cos.M_NH)))  # fmt: skip
        fastest = lam[np.argmax(lam.real)]
        assert fastest.real * omega_dt > 40  # these modes would make explicit Euler diverge (docs/theory.md §2.7)


def test_discrete_eigenvalues_follow_the_stability_function():
    """Linear mode: eig(A_d) = R(−h eig(J)) for the frozen system, J = M_NH⁻¹ D L⁻¹ M_NH (an invariant of the
    discretisation)."""
    h = 0.7
    core = FixedStepCore(MODEL_SMALL, h, mode="linear", skew_rad=math.radians(35))
    s = MODEL_SMALL.cos
    n = s.size
    amp = np.empty((n, n))
    for k in range(n):
        core.state.alpha_c = np.eye(n)[k]
        core.state.lambda_m_prev = None
        amp[:, k] = core.step(np.zeros(n), np.zeros(MODEL_SMALL.sin.size)).alpha_c
    jac = np.linalg.solve(s.M_NH, s.D @ np.linalg.solve(s.influence(math.tan(math.radians(17.5))), s.M_NH))
    g = GAMMA_SDIRK
    z = -h * np.linalg.eigvals(jac)
    expected = (1 + (1 - 2 * g) * z) / (1 - g * z) ** 2
    got = np.linalg.eigvals(amp)
    for e in expected:
        assert np.min(np.abs(got - e)) < 1e-10


@pytest.mark.parametrize(("mu", "lambda_f"), [(0.0, 0.0), (0.0, 0.03), (0.15, 0.01), (0.3, -0.02), (0.0, -0.3)])
def test_discrete_steady_state_equals_the_continuous_one(mu, lambda_f):
    """A fixed point of the step is the continuous steady state (momentum λ_m, states) to 1e-12."""
    m = MODEL_SMALL
    tau_c, tau_s = m.tau_from_rotor_coefficients(0.007, 4e-4, -3e-4)
    a_c, a_s, lam, flow = m.steady_rotor(tau_c, tau_s, mu, lambda_f)
    assert lam * flow.V_T == pytest.approx(0.007 / 2, rel=1e-12)  # momentum theory λ_m = C_T/(2 V_T)
    core = FixedStepCore(m, 0.5)
    core.state.lambda_m = lam * 1.3  # off the fixed point, on its side of the branch (descent has two attractors)
    st = _run(core, tau_c, tau_s, 4000, mu, lambda_f)
    assert st.lambda_m == pytest.approx(lam, rel=1e-12)
    assert np.max(np.abs(st.alpha_c - a_c)) <= 1e-12 * np.max(np.abs(a_c))
    assert np.max(np.abs(st.alpha_s - a_s)) <= 1e-12 * max(np.max(np.abs(a_c)), 1e-30)


def test_hover_loading_step_settles_to_momentum_theory():
    """Hover, (12, 8), C_T step 0.004 → 0.008: λ_m → sqrt(C_T/2).

    In exact arithmetic the fixed point is exact (see the (6, 4) steady-state test at 1e-12).  With the even states
    cond(M_NH) ≈ cond(L) ≈ 4e6 for (12, 8), so every step rounds the states at ~1e-10 relative and λ_m wanders by
    ~1e-10 about the fixed point: the tolerance is that rounding floor.
    """
    m = MODEL_FULL
    core = FixedStepCore(m, 0.25)
    t1 = m.tau_from_rotor_coefficients(0.004)
    core.initialize_steady(*t1)
    _run(core, *t1, 50)
    assert core.state.lambda_m == pytest.approx(math.sqrt(0.002), rel=2e-10)
    t2 = m.tau_from_rotor_coefficients(0.008)
    history = [core.step(*t2).lambda_m for _ in range(3000)]
    assert history[-1] == pytest.approx(math.sqrt(0.004), rel=2e-10)
    assert core.state.clamp_count == 0


@pytest.mark.parametrize(("odd", "even"), [(4, 2), (6, 4), (12, 8)])
def test_tenfold_thrust_step_in_hover_raises_the_mean_inflow_monotonically(odd, even):
    """C_T 0.001 → 0.01 in hover: λ_m rises monotonically to sqrt(C_T/2) with no clamp.

    This guards the mean-inflow definition (FiniteStateModel.mean_inflow).  With the full-L form (2/√3)[L⁻¹ M_NH
    α]_(0,1) the even states first pull λ_m down: measured with (4, 2), λ_m reached −0.006, the mass flow hit its floor
    179 times and λ_m overshot to 0.45 (6.4× the final 0.0707); (12, 8) overshot by 3.5 %.  A 1e-12 allowance per step
    for rounding near the end (λ_m ≈ 0.07, cond(L) ≈ 4e6 for (12, 8): see the hover step test above).
    """
    m = FiniteStateModel(odd, even)
    core = FixedStepCore(m, 0.25)
    core.initialize_steady(*m.tau_from_rotor_coefficients(0.001))
    tau = m.tau_from_rotor_coefficients(0.01)
    history = np.array([core.step(*tau).lambda_m for _ in range(4000)])
    assert np.all(np.diff(history) >= -1e-12)
    assert history[-1] == pytest.approx(math.sqrt(0.005), rel=1e-9)  # 1000 rad: settled to the rounding floor
    assert core.state.clamp_count == 0


def test_second_order_convergence_against_a_tight_ode_solution():
    """Forward flight (μ = 0.2, χ changing with λ_m), loading step from a trimmed state: the error at t = 4 falls by
    4 each time the step halves (order 2), against solve_ivp (Radau, rtol 1e-10) of the continuous equations."""
    m = MODEL_SMALL
    mu, lf = 0.2, 0.02
    tc, ts = m.tau_from_rotor_coefficients(0.008, 5e-4, -3e-4)
    a0c, a0s, l0, _ = m.steady_rotor(*m.tau_from_rotor_coefficients(0.004), mu, lf)
    nc = m.cos.size
    guess = [l0]

    def rhs(_t, y):
        dc, ds, lam = m.rotor_rhs(y[:nc], y[nc:], tc, ts, mu, lf, guess=guess[0])
        guess[0] = lam
        return np.concatenate([dc, ds])

    big_t = 4.0
    ref = solve_ivp(rhs, (0, big_t), np.concatenate([a0c, a0s]), method="Radau", rtol=1e-10, atol=1e-13).y[:, -1]
    errs = []
    for h in (0.1, 0.05, 0.025):
        core = FixedStepCore(m, h)
        core.state.alpha_c, core.state.alpha_s, core.state.lambda_m = a0c.copy(), a0s.copy(), l0
        st = _run(core, tc, ts, int(round(big_t / h)), mu, lf)
        errs.append(np.max(np.abs(np.concatenate([st.alpha_c, st.alpha_s]) - ref)))
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    # 4 = 2² in the asymptotic range, which starts near h = 0.1 here: the mean-inflow row is extrapolated in X over
    # up to 8 steps, an O((8h)²) term that is not yet small at h = 0.2 (ratio 3.46 there)
    assert all(3.5 < r < 4.6 for r in ratios), ratios


def test_vortex_ring_and_windmill_states_stay_finite_and_count_clamps():
    m = MODEL_SMALL
    tc, ts = m.tau_from_rotor_coefficients(0.006)
    for lambda_f in np.linspace(-0.12, 0.05, 18):  # through λ_f + λ_m = 0 (ideal autorotation)
        core = FixedStepCore(m, 1.0)
        core.state.lambda_m = 0.05
        st = _run(core, tc, ts, 300, 0.0, lambda_f)
        assert np.all(np.isfinite(st.alpha_c)) and math.isfinite(st.lambda_m)
        assert st.flow.V_T >= MIN_MASS_FLOW and st.flow.V_m >= MIN_MASS_FLOW
    core = FixedStepCore(m, 1.0)  # start at rest in hover: V_T = 0 → floored, and counted
    core.step(tc, ts, 0.0, 0.0)
    assert core.state.clamp_count >= 1


@pytest.mark.parametrize("omega_dt", [0.01, 1.5, 3.0])
@pytest.mark.parametrize(("mu", "lambda_f"), [(0.0, 0.0), (0.35, 0.02), (1.0, -0.1), (0.0, -0.4)])
def test_rotor_mode_full_truncation_stays_bounded(omega_dt, mu, lambda_f):
    """(12, 8) in the nonlinear rotor mode, from hover, climb, μ = 1 and windmill brake: after a C_T and moment step
    the state stays bounded (the NH components are O(1) at μ = 0.35: the coordinates are ill-conditioned, so the
    bound is relative to the steady states) and, at the large steps, settles on the new steady state."""
    m = MODEL_FULL
    core = FixedStepCore(m, omega_dt)
    tau0 = m.tau_from_rotor_coefficients(0.006, 1e-4, -1e-4)
    tau = m.tau_from_rotor_coefficients(0.009, -2e-4, 3e-4)
    core.initialize_steady(*tau0, mu, lambda_f)
    a0 = np.max(np.abs(core.state.alpha_c))
    a1, _, lam1, _ = m.steady_rotor(*tau, mu, lambda_f)
    scale = max(a0, np.max(np.abs(a1)))
    # 400 rad: the slowest hover mode of (12, 8) decays as exp(−0.055 t) (eigenvalues of linearize's A), so the
    # λ_m error is 5e-4 at 100 rad, 2e-6 at 200 and 4e-11 at 400 (measured)
    steps = int(400 / omega_dt) if omega_dt >= 1 else 600
    peak = 0.0
    for _ in range(steps):
        st = core.step(*tau, mu, lambda_f)
        peak = max(peak, np.max(np.abs(st.alpha_c)))
    assert np.all(np.isfinite(st.alpha_c)) and math.isfinite(st.lambda_m)
    assert peak < 10 * scale  # no growth: a blow-up would pass this by orders of magnitude
    if omega_dt >= 1.5:  # the new trim is reached
        assert st.lambda_m == pytest.approx(lam1, rel=1e-6)


def test_step_is_fixed_for_the_life_of_the_core():
    core = FixedStepCore(MODEL_SMALL, 0.1)
    with pytest.raises(AttributeError):
        core.dt = 1.0


def test_inputs_are_validated_by_name_and_shape():
    core = FixedStepCore(MODEL_SMALL, 0.1)
    with pytest.raises(InflowDimensionError, match=r"tau_c has shape \(3,\), expected \(25,\)"):
        core.step(np.zeros(3), np.zeros(MODEL_SMALL.sin.size))
    with pytest.raises(InflowConfigError, match="tau_s has non-finite"):
        core.step(np.zeros(MODEL_SMALL.cos.size), np.full(MODEL_SMALL.sin.size, np.nan))
    with pytest.raises(InflowConfigError, match="dt must be finite and > 0"):
        FixedStepCore(MODEL_SMALL, 0.0)
    with pytest.raises(InflowConfigError, match="mu must be finite"):
        core.step(np.zeros(MODEL_SMALL.cos.size), np.zeros(MODEL_SMALL.sin.size), float("inf"), 0.0)


def test_variable_step_length():
    """An explicit h equal to dt reproduces the fixed step bit for bit; a varying h (a varying rotor speed) keeps the
    steady state exactly."""
    m = MODEL_SMALL
    tau = m.tau_from_rotor_coefficients(0.007, 2e-4, -1e-4)
    a, b = FixedStepCore(m, 0.2), FixedStepCore(m, 0.2)
    a.initialize_steady(*m.tau_from_rotor_coefficients(0.005), 0.1, 0.01)
    b.initialize_steady(*m.tau_from_rotor_coefficients(0.005), 0.1, 0.01)
    for _ in range(20):
        sa, sb = a.step(*tau, 0.1, 0.01), b.step(*tau, 0.1, 0.01, h=0.2)
    assert np.array_equal(sa.alpha_c, sb.alpha_c) and sa.lambda_m == sb.lambda_m
    core = FixedStepCore(m, 0.2)
    _, _, lam, _ = m.steady_rotor(*tau, 0.1, 0.01)
    core.initialize_steady(*tau, 0.1, 0.01)
    for k in range(50):
        st = core.step(*tau, 0.1, 0.01, h=0.1 + 0.2 * (k % 3))
    assert st.lambda_m == pytest.approx(lam, rel=1e-12)
    with pytest.raises(InflowConfigError, match="step h must be finite and > 0"):
        core.step(*tau, 0.1, 0.01, h=-1.0)



def test_the_carried_products_follow_the_state_arrays():
    """The core carries M_NH α beside α (CoreState.nh).  A copy continues bit for bit; assigning new state arrays
    makes the next step start from them (the products recomputed), as a core given that state fresh does."""
    core = FixedStepCore(MODEL_SMALL, 0.2)
    tau_c, tau_s = MODEL_SMALL.tau_from_rotor_coefficients(0.006, 1e-4, -2e-4)
    core.initialize_steady(tau_c, tau_s, 0.15, -0.01)
    _run(core, tau_c * 1.2, tau_s, 5, 0.15, -0.01)
    saved = core.state.copy()
    a = core.step(tau_c, tau_s, 0.15, -0.01)
    core.state = saved
    b = core.step(tau_c, tau_s, 0.15, -0.01)
    assert np.array_equal(a.alpha_c, b.alpha_c) and np.array_equal(a.alpha_s, b.alpha_s)
    # replace the state arrays: the carried products no longer belong to them
    changed = core.state.copy()
    changed.alpha_c = 2.0 * changed.alpha_c
    fresh = changed.copy()
    fresh.nh = None
    core.state = changed
    got = core.step(tau_c, tau_s, 0.15, -0.01)
    core.state = fresh
    want = core.step(tau_c, tau_s, 0.15, -0.01)
    assert np.array_equal(got.alpha_c, want.alpha_c) and got.lambda_m == want.lambda_m
    # and the step really started from the doubled state (not from the products of the old one)
    core.state = saved.copy()
    assert not np.allclose(core.step(tau_c, tau_s, 0.15, -0.01).alpha_c, got.alpha_c)


def _states(st):
    return np.concatenate([st.alpha_c, st.alpha_s])


def test_stage_matrix_is_reused_with_one_refinement_and_matches_an_lu_every_step(monkeypatch):
    """The stage matrix is factorised every STAGE_REFRESH steps (or on a coefficient move), and each stage is refined
    once against the current matrix (stepper module docstring).  Against an LU every step (STAGE_REFRESH = 1), a
    thrust and cyclic step at μ = 0.1, Ω·dt = 0.28, (6, 4), 20 rad: the states differ by 1.8e-5 of their peak
    (measured); without the refinement by 4.2e-3, so the bound 1e-4 of the peak catches a lost refinement."""
    m = MODEL_SMALL
    mu, lf, h = 0.1, 0.0, 0.28
    tc, ts = m.tau_from_rotor_coefficients(0.003, 5e-4, -3e-4)

    def run():
        core = FixedStepCore(m, h)
        core.initialize_steady(*m.tau_from_rotor_coefficients(0.006), mu, lf)
        return [_states(core.step(tc, ts, mu, lf)) for _ in range(72)]

    factorisations = []
    real = FixedStepCore._factorise
    monkeypatch.setattr(FixedStepCore, "_factorise",
                        staticmethod(lambda *a: factorisations.append(1) or real(*a)))  # fmt: skip
    reused = np.array(run())
    n_reused = len(factorisations)
    monkeypatch.setattr(stepper, "STAGE_REFRESH", 1)
    every = np.array(run())
    assert len(factorisations) - n_reused == 2 * 72  # two sets, every step
    assert n_reused < 0.75 * 2 * 72  # the transient refactors often (coefficient moves); a settled state every 8th
    assert np.max(np.abs(reused - every)) < 1e-4 * np.max(np.abs(every))


def test_a_settled_trim_factorises_at_most_every_eighth_step_and_keeps_its_steady_state(monkeypatch):
    """In a steady trim the coefficients move by rounding only: at most one factorisation per set every
    STAGE_REFRESH steps (none where the coefficients repeat to the bit), and the steady state stays the continuous
    one (1e-12: (6, 4) has cond(M_NH) ≈ 1e3)."""
    m = MODEL_SMALL
    tau = m.tau_from_rotor_coefficients(0.007, 2e-4, -1e-4)
    core = FixedStepCore(m, 0.25)
    a_c, _, lam, _ = m.steady_rotor(*tau, 0.2, 0.02)
    core.initialize_steady(*tau, 0.2, 0.02)
    steps = []
    real = FixedStepCore._factorise
    monkeypatch.setattr(FixedStepCore, "_factorise",
                        staticmethod(lambda *a: steps.append(core.state.steps) or real(*a)))  # fmt: skip
    for _ in range(40):
        st = core.step(*tau, 0.2, 0.02)
    assert steps[:2] == [0, 0] and all(k % stepper.STAGE_REFRESH == 0 for k in steps)
    assert st.lambda_m == pytest.approx(lam, rel=1e-12)
    assert np.max(np.abs(st.alpha_c - a_c)) < 1e-12 * np.max(np.abs(a_c))


def test_a_state_restored_on_another_core_continues_bit_for_bit():
    """The stage factorisation travels with the state (CoreState.stage): a fresh core given a saved state steps as the
    core that made it (an LU of its own would round differently)."""
    m = MODEL_SMALL
    tc, ts = m.tau_from_rotor_coefficients(0.006, 1e-4, -2e-4)
    a = FixedStepCore(m, 0.2)
    a.initialize_steady(tc, ts, 0.15, -0.01)
    _run(a, tc * 1.2, ts, 5, 0.15, -0.01)
    b = FixedStepCore(m, 0.2)
    b.state = a.state.copy()
    for _ in range(3):
        sa, sb = a.step(tc, ts, 0.15, -0.01), b.step(tc, ts, 0.15, -0.01)
        assert np.array_equal(_states(sa), _states(sb)) and sa.lambda_m == sb.lambda_m


@pytest.mark.parametrize("bad", [-0.01, 1.5, math.nan, math.inf, "0.05", True])
def test_stage_max_change_out_of_range_is_refused_by_name(bad):
    with pytest.raises(InflowConfigError, match="stage_max_change"):
        FixedStepCore(MODEL_SMALL, 0.1, stage_max_change=bad)


@pytest.mark.parametrize("name", ["stage_refresh", "consistency_refresh"])
@pytest.mark.parametrize("bad", [0, -3, 2.0, "8", True])
def test_refresh_intervals_out_of_range_are_refused_by_name(name, bad):
    with pytest.raises(InflowConfigError, match=f"{name} must be a whole number of steps >= 1, got {bad!r}"):
        FixedStepCore(MODEL_SMALL, 0.1, **{name: bad})


def test_a_settled_trim_refactorises_on_the_cores_own_refresh_interval(monkeypatch):
    """``stage_refresh`` and ``consistency_refresh`` replace the module's counts: in a settled trim (the coefficients
    move by rounding only) the LUs and the mean-inflow rows come at multiples of the core's interval, 5 here."""
    m = MODEL_SMALL
    tau = m.tau_from_rotor_coefficients(0.007, 2e-4, -1e-4)
    core = FixedStepCore(m, 0.25, stage_refresh=5, consistency_refresh=5)
    core.initialize_steady(*tau, 0.2, 0.02)
    lus, rows = [], []
    real_lu, real_rows = FixedStepCore._factorise, FixedStepCore._mean_inflow_rows
    monkeypatch.setattr(FixedStepCore, "_factorise",
                        staticmethod(lambda *a: lus.append(core.state.steps) or real_lu(*a)))  # fmt: skip
    monkeypatch.setattr(FixedStepCore, "_mean_inflow_rows",
                        lambda self, *a: rows.append(self.state.steps) or real_rows(self, *a))  # fmt: skip
    for _ in range(30):
        core.step(*tau, 0.2, 0.02)
    assert lus[:2] == [0, 0] and all(k % 5 == 0 for k in lus)
    assert rows[0] == 0 and all(k % 5 == 0 for k in rows) and len(rows) > 1


def _periodic_load_errors(stage_max_change: float, steps_h=(0.4, 0.2, 0.1, 0.05)):
    """Near hover (μ = 0.05), a 2/rev C_T of 60 % of its mean and 2/rev moments (the blades' loads, which move V_m
    by more than STAGE_MAX_CHANGE in a step at Ω·dt ≥ 0.2), τ at each step's midpoint: the states' error at t = 8
    against solve_ivp (Radau, rtol 1e-10) relative to their peak, and the LUs made, for each step."""
    m = MODEL_SMALL
    mu, lf = 0.05, 0.0
    a0c, a0s, l0, _ = m.steady_rotor(*m.tau_from_rotor_coefficients(0.006), mu, lf)

    def tau(t):
        return m.tau_from_rotor_coefficients(0.006 * (1 + 0.6 * math.sin(2 * t)), 5e-4 * math.cos(2 * t),
                                             -3e-4 * math.sin(2 * t))  # fmt: skip

    nc = m.cos.size
    guess = [l0]

    def rhs(t, y):
        dc, ds, lam = m.rotor_rhs(y[:nc], y[nc:], *tau(t), mu, lf, guess=guess[0])
        guess[0] = lam
        return np.concatenate([dc, ds])

    big_t = 8.0
    ref = solve_ivp(rhs, (0, big_t), np.concatenate([a0c, a0s]), method="Radau", rtol=1e-10, atol=1e-13).y[:, -1]
    errs, lus = [], []
    for h in steps_h:
        core = FixedStepCore(m, h, stage_max_change=stage_max_change)
        core.state.alpha_c, core.state.alpha_s, core.state.lambda_m = a0c.copy(), a0s.copy(), l0
        for k in range(int(round(big_t / h))):
            st = core.step(*tau((k + 0.5) * h), mu, lf)
        errs.append(np.max(np.abs(np.concatenate([st.alpha_c, st.alpha_s]) - ref)) / np.max(np.abs(ref)))
        lus.append(core.factorisations)
    return np.array(errs), lus


def test_a_loose_refactorisation_bound_keeps_second_order_under_periodic_loads():
    """The rotor FMU's bound (ROTOR_STAGE_MAX_CHANGE) against an LU every step (bound 0) under 2/rev loads, h = 0.4
    to 0.05: the error falls as h² (measured over the 8× range: 46× at the bound, 58× with an LU every step; first
    order would give 8×), stays within 30 % of the LU-every-step error at each h (measured 1.5 %, 7 %, 28 %, 28 %:
    the O(ε²) of the refinement with ε up to the bound, beside the scheme's own 7.6e-3 to 1.3e-4 of the peak), and
    the bound saves LUs (measured 8/20 to 20/160 against 20/20 to 160/160)."""
    from rotor_inflow_fmu.generate import ROTOR_STAGE_MAX_CHANGE

    exact, lus_exact = _periodic_load_errors(0.0)
    errs, lus = _periodic_load_errors(ROTOR_STAGE_MAX_CHANGE)
    assert lus_exact == [20, 40, 80, 160]  # the bound 0 refactorises at every step whose coefficients moved
    assert all(a < 0.6 * b for a, b in zip(lus, lus_exact, strict=True)), lus
    assert errs[0] / errs[-1] > 40.0, errs  # 64 = 8² for order 2; 8 for order 1
    assert np.all(errs <= 1.3 * exact), (errs, exact)
