"""The time-domain blade-element rotor (jsbsim_bridge.rotor_be) against closed forms of rigid-blade flapping."""

import math

import numpy as np
import pytest

from jsbsim_bridge.rotor_be import BladeRotor, BladeRotorSpec

OMEGA = 33.93  # [rad/s] AH-1S
R = 6.7056  # [m]
DT = 1.0 / 120.0


def _spec(**kw):
    base = dict(blades=2, radius_m=R, chord_m=0.6858, twist_rad=0.0, hinge_offset_m=0.0, flap_inertia_kgm2=1874.0,
                flap_mass_moment_kgm=378.0)  # AH-1S: 1382 slug ft², 85 slug ft  # fmt: skip
    base.update(kw)
    return BladeRotorSpec(**base)


def _uniform(w):
    return lambda r_bar, psi: np.full((psi.size, r_bar.size), w)


def _run(rotor, seconds, rho=1.225, v=(0.0, 0.0, 0.0), rates=(0.0, 0.0, 0.0), controls=(0.0, 0.0, 0.0), w=0.0):
    loads = None
    for _ in range(int(round(seconds / DT))):
        loads = rotor.step(DT, OMEGA, rho, v, rates, (0.0, 0.0, 0.0), controls, _uniform(w))
    return loads


@pytest.mark.parametrize("offset_m", [0.0, 1.0])
def test_free_flapping_in_vacuum_has_the_hinge_offset_frequency(offset_m):
    """No air: β̈ + ν²Ω²β = 0 with ν² = 1 + e S_β/I_β (the centrifugal stiffening of an offset hinge).  The period,
    from the zero crossings over 3 s, to 0.2 % (Heun's phase error at 5° sub-steps is 0.02 %)."""
    spec = _spec(hinge_offset_m=offset_m)
    rotor = BladeRotor(spec)
    rotor.beta[:] = 0.05
    t, prev, crossings = 0.0, rotor.beta[0], []
    for _ in range(360):
        rotor.step(DT, OMEGA, 1e-12, (0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0), _uniform(0.0))
        t += DT
        now = rotor.beta[0]
        if prev * now < 0:  # a zero crossing, placed by linear interpolation within the frame
            crossings.append(t - DT * now / (now - prev))
        prev = now
    period = 2 * (crossings[-1] - crossings[0]) / (len(crossings) - 1)
    nu = math.sqrt(1 + offset_m * spec.flap_mass_moment_kgm / spec.flap_inertia_kgm2)
    assert period == pytest.approx(2 * math.pi / (nu * OMEGA), rel=2e-3)
    assert abs(rotor.beta[0]) <= 0.0501  # no growth beyond the start amplitude (Heun's growth is (νΩh)⁴/4 a step)


@pytest.mark.parametrize("sense", [1.0, -1.0])
@pytest.mark.parametrize("axis", ["pitch", "roll"])
def test_a_blade_in_vacuum_keeps_its_plane_while_the_hub_turns(sense, axis):
    """The gyroscope: with no air and a central hinge the blades keep their plane in inertial space, so relative to
    a hub pitching nose-up at q the disk tilts nose-down, β = q t cos ψ; rolling right at p, the disk's right side
    rises, β = s p t sin ψ (the right is ψ = 90° for s = +1).  That is the exact solution of β̈ + Ω²β = 2Ω(p cos ψ −
    q sin ψ) started on it; the rotor's equations are not written in that form but from the vectors.  To 1 % of
    the 0.05 rad tilt after 1 s (the terms in q² and the small-angle form of the solution)."""
    rate = 0.05
    rates = (0.0, rate, 0.0) if axis == "pitch" else (rate, 0.0, 0.0)
    rotor = BladeRotor(_spec(rotation_sense=sense))
    psi = rotor.psi + rotor._offsets
    rotor.beta_dot[:] = rate * (np.cos(psi) if axis == "pitch" else sense * np.sin(psi))
    for _ in range(120):
        rotor.step(DT, OMEGA, 1e-12, (0, 0, 0), rates, (0, 0, 0), (0, 0, 0), _uniform(0.0))
    psi = rotor.psi + rotor._offsets
    want = rate * 1.0 * (np.cos(psi) if axis == "pitch" else sense * np.sin(psi))
    assert np.max(np.abs(rotor.beta - want)) <= 0.01 * rate


def test_hover_coning_is_the_closed_form():
    """Hover, central hinge, no twist, uniform inflow λ: I_β Ω² β_0 = ∫ r (½ρ c a)(Ω²r²θ_0 − Ω²R λ r) dr over the
    lifting span r_0..B R, β_0 = γ[θ_0 (B⁴ − r_0⁴)/8 − λ (B³ − r_0³)/6] with γ = ρ a c R⁴/I_β, a = 2π.  To 2 %:
    the closed form has no drag and takes cos φ = 1 (φ reaches 0.3 rad at the root)."""
    spec = _spec()
    rotor = BladeRotor(spec)
    theta0, lam = math.radians(8.0), 0.04
    _run(rotor, 3.0, controls=(theta0, 0.0, 0.0), w=lam * OMEGA * R)
    gamma = 1.225 * 2 * math.pi * spec.chord_m * R**4 / spec.flap_inertia_kgm2
    r0, b = spec.root_cutout, spec.tip_loss_b
    want = gamma * (theta0 * (b**4 - r0**4) / 8 - lam * (b**3 - r0**3) / 6)
    beta0, beta1c, beta1s = rotor.flapping_harmonics()
    assert beta0 == pytest.approx(want, rel=0.02)
    assert abs(beta1c) < 1e-4 and abs(beta1s) < 1e-4


@pytest.mark.parametrize("cyclic", [(2.0, 0.0), (0.0, 2.0), (-1.5, 1.0)])
def test_in_hover_the_tip_path_plane_follows_the_cyclic(cyclic):
    """Central hinge, hover: β_1s = θ_1c and β_1c = −θ_1s (the 90° lag of a blade flapping at resonance, with
    the aerodynamic damping and the cyclic's moment both weighted by ∫ r³: exact in linear theory for any span).
    To 3 % of the cyclic (drag, cos φ ≠ 1)."""
    th1c, th1s = (math.radians(c) for c in cyclic)
    rotor = BladeRotor(_spec())
    _run(rotor, 3.0, controls=(math.radians(8.0), th1c, th1s), w=0.04 * OMEGA * R)
    _, beta1c, beta1s = rotor.flapping_harmonics()
    size = math.hypot(th1c, th1s)
    assert abs(beta1s - th1c) <= 0.03 * size and abs(beta1c + th1s) <= 0.03 * size


def test_thrust_and_torque_in_hover_are_strip_theory():
    """Hover with coning settled: the thrust is the blades' normal force (up the shaft), and the power Q Ω exceeds
    the induced power T v_i by the profile power.  That is at least σ C_d0/8 ρA(ΩR)³ (B⁴ − r_0⁴) from the section's
    C_d0 = 0.008 alone, and less than twice that: its 0.5 α² term adds about a half at these angles."""
    rotor = BladeRotor(_spec())
    w = 0.04 * OMEGA * R
    loads = _run(rotor, 3.0, controls=(math.radians(8.0), 0.0, 0.0), w=w)
    assert loads.thrust_n > 0 and loads.torque_nm > 0
    # the hub's thrust is the normal forces tilted by the coning; 1 % bounds the rest of the hub's vertical force
    # in a steady hover (the flap inertia's mean, and the normal forces' tilt beyond the mean coning)
    assert loads.thrust_n == pytest.approx(np.mean(loads.normal_forces.sum(axis=(1, 2))) * math.cos(
        rotor.flapping_harmonics()[0]), rel=0.01)  # fmt: skip
    spec = rotor.spec
    sigma = spec.blades * spec.chord_m / (math.pi * R)
    floor = sigma * 0.008 / 8 * 1.225 * math.pi * R**2 * (OMEGA * R) ** 3 * (spec.tip_loss_b**4 - spec.root_cutout**4)
    profile = loads.torque_nm * OMEGA - loads.thrust_n * w
    assert floor < profile < 2 * floor


def test_halving_the_azimuth_step_does_not_change_the_result():
    """Forward flight (μ ≈ 0.15 with cyclic and an offset hinge): 5° against 2.5° sub-steps, after 2 s.  Loads
    to 0.2 % of the thrust, flapping to 1e-4 rad: the integration is converged at the default step."""
    out = []
    for step in (5.0, 2.5):
        rotor = BladeRotor(_spec(hinge_offset_m=1.0), substep_rad=math.radians(step))
        loads = _run(rotor, 2.0, v=(-0.15 * OMEGA * R, 0.0, 0.0), controls=(math.radians(9), math.radians(1),
                     math.radians(-3)), w=0.03 * OMEGA * R)  # fmt: skip
        out.append((loads, np.array(rotor.flapping_harmonics())))
    (a, fa), (b, fb) = out
    scale = abs(a.thrust_n)
    assert np.max(np.abs(a.force - b.force)) <= 2e-3 * scale
    assert np.max(np.abs(a.moment - b.moment)) <= 2e-3 * scale * R
    assert np.max(np.abs(fa - fb)) <= 1e-4


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="hinge_offset_m"):
        _spec(hinge_offset_m=2.0)
    with pytest.raises(ValueError, match="rotation_sense"):
        _spec(rotation_sense=0.5)
    rotor = BladeRotor(_spec())
    with pytest.raises(ValueError, match="omega"):
        rotor.step(DT, 0.0, 1.2, (0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0), _uniform(0.0))


@pytest.mark.parametrize("sense", [1.0, -1.0])
def test_step_equals_the_vector_form_oracle(sense):
    """The production evaluation has the blade frame's products worked out by hand; the oracle forms every cross
    product (tests/rotor_be_reference.py, the first implementation; the frame loop is shared).  40 frames with random
    free stream, body rates and angular accelerations, a flap spring, both rotation senses: loads, normal forces and
    flapping agree to 1e-12 relative (measured 6e-14: the same terms, grouped differently)."""
    import dataclasses

    from rotor_be_reference import ReferenceBladeRotor

    from jsbsim_bridge.aircraft import rotor_geometry
    from jsbsim_bridge.coupling_be import DiskGridInflow, rotor_spec

    rng = np.random.default_rng(1)
    spec = dataclasses.replace(rotor_spec(rotor_geometry()), rotation_sense=sense, flap_spring_nm_rad=5000.0)
    fast, ref = BladeRotor(spec), ReferenceBladeRotor(spec)
    inflow = DiskGridInflow(10, 24, sense)
    inflow.w = rng.uniform(5.0, 15.0, (10, 24))
    for rotor in (fast, ref):
        rotor.psi, rotor.beta, rotor.beta_dot = 1.234, np.array([0.05, 0.02]), np.array([0.3, -0.2])
    for _ in range(40):
        args = (1 / 120, 33.9, 1.2, rng.normal(0, 10, 3), rng.normal(0, 0.3, 3), rng.normal(0, 2, 3),
                (0.27, 0.02, -0.03), inflow)  # fmt: skip
        a, b = fast.step(*args), ref.step(*args)
        for x, y in ((a.force, b.force), (a.moment, b.moment), (a.torque_nm, b.torque_nm),
                     (a.normal_forces, b.normal_forces), (fast.beta, ref.beta), (fast.beta_dot, ref.beta_dot)):
            assert np.max(np.abs(np.asarray(x) - y)) <= 1e-12 * np.max(np.abs(y))
