"""The terminal attractor (eqs. 17-20, Appendix B, Proposition 1)."""

import math

import numpy as np
import pytest

from formation_ros.core.terminal_attractor import (AttractorExponentError, attractor_gain,
                                                   attractor_rate, attractor_solution,
                                                   check_exponent, real_power)

OMEGA = [(1, 3), (2, 3), (1, 5), (2, 5), (4, 5), (3, 7), (6, 7)]


def cbrt(x):
    return math.copysign(abs(x) ** (1 / 3), x)


@pytest.mark.parametrize('z0', [8.0, -8.0, 0.37, -12.5])
def test_paper_alpha_formula_is_consistent_with_eq20_for_p2_q3(z0):
    T_r = 1.5
    paper_alpha = math.copysign(abs(z0) ** (1 / 3), z0) / (T_r / 3)
    alpha = attractor_gain(z0, T_r, 2, 3)
    assert alpha == pytest.approx(paper_alpha, rel=1e-14)

    def eq20(t):
        # eq. (20) with the real cube root: l_e = ((l_d - l(0))^(1/3) - alpha t / 3)^3
        return (cbrt(z0) - alpha * t / 3) ** 3

    assert abs(eq20(T_r)) < 1e-12                        # reaches the target exactly at T_r
    for t in np.linspace(0.01, T_r - 0.01, 9):
        h = 1e-6
        dz = (eq20(t + h) - eq20(t - h)) / (2 * h)
        # eq. (17) in the error: z_dot = -l_dot = -alpha z^(2/3)
        assert dz == pytest.approx(-alpha * real_power(eq20(t), 2, 3), rel=1e-6, abs=1e-9)
        assert eq20(t) == pytest.approx(attractor_solution(z0, t, T_r, 2, 3), rel=1e-12)


def test_real_power_takes_real_odd_roots():
    assert real_power(-8.0, 1, 3) == pytest.approx(-2.0)
    assert real_power(-8.0, 2, 3) == pytest.approx(4.0)
    assert real_power(8.0, 2, 3) == pytest.approx(4.0)
    assert real_power(0.0, 2, 3) == 0.0
    assert real_power(-32.0, 3, 5) == pytest.approx(-8.0)


def sampled_attractor(z0, T_r, p, q, n):
    """The error under the sampled law: the rate of eq. (17) held over each step, as the
    l-l controller applies it (zero-order hold). Returns the errors at every step."""
    dt = T_r / n
    alpha = attractor_gain(z0, T_r, p, q)
    zs = [z0]
    for _ in range(n):
        zs.append(zs[-1] - dt * attractor_rate(zs[-1], z0, alpha, p, q))
    return np.array(zs)


@pytest.mark.parametrize('z0', [7.25, -3.5, 18.1325 - 9.4])
def test_paper_attractor_reaches_target_at_T_r_to_1e6_without_overshoot(z0):
    zs = sampled_attractor(z0, 1.5, 2, 3, 15000)          # the paper's dt = 1e-4
    assert abs(zs[-1]) < 1e-6
    # never past the target: the last sampled step may land 1e-11 beyond it, where the
    # one-sided law of even p stops (attractor_rate); that is float rounding, not overshoot
    assert np.all(zs * np.sign(z0) >= -1e-9)
    assert np.all(np.diff(np.abs(zs))[np.abs(zs[:-1]) > 1e-9] <= 0.0)   # monotone (Prop. 2)


@pytest.mark.parametrize('p,q', OMEGA)
@pytest.mark.parametrize('z0', [7.25, -3.5])
def test_every_omega_attractor_reaches_its_target(p, q, z0):
    zs = sampled_attractor(z0, 1.5, p, q, 150000)
    assert abs(zs[-1]) < 2e-6
    # a sampled step may land past 0 by a hair: odd p pulls it back, even p stops there
    over = np.max(-zs * np.sign(z0))
    assert over <= 2e-6
    band = np.abs(zs) > 2e-6
    assert np.all(np.diff(np.abs(zs))[band[:-1]] <= 0.0)


@pytest.mark.parametrize('p,q', [(3, 3), (4, 3), (1, 2), (2, 4), (0, 3), (-1, 3), (1.5, 3)])
def test_exponents_outside_omega_are_refused(p, q):
    with pytest.raises(AttractorExponentError, match='Proposition 1|positive integer'):
        check_exponent(p, q)


@pytest.mark.parametrize('p,q', OMEGA)
def test_omega_members_are_accepted(p, q):
    check_exponent(p, q)


def _integrate(rate, z0, alpha, T, rho, disturbance, dt=1e-4):
    """l = l_d - z under l_dot = rate(z) + disturbance(t) (Euler); returns z at T."""
    z, t = z0, 0.0
    for _ in range(int(round(T / dt))):
        z -= dt * (rate(z) + disturbance(t))
        t += dt
    return z


@pytest.mark.parametrize('z0', [6.0, -4.0])
@pytest.mark.parametrize('p, q', [(2, 3), (1, 3), (3, 5)])
def test_the_robust_attractor_reaches_its_band_by_T_r_under_a_bounded_disturbance(z0, p, q):
    """|delta| <= rho on l_dot (a noisy distance, a late command): the robust law is within
    its band at T_r; the paper's attractor under the same disturbance is left farther off."""
    from formation_ros.core.terminal_attractor import attractor_rate, robust_attractor_rate
    T, rho, band = 1.5, 1.0, 0.02
    alpha = attractor_gain(z0, T, p, q)

    def delta(t):
        return 0.95 * rho * math.copysign(1.0, math.sin(9.0 * t + 0.3))

    robust = _integrate(lambda z: robust_attractor_rate(z, alpha, p, q, rho, band), z0, alpha,
                        T, rho, delta)
    paper = _integrate(lambda z: attractor_rate(z, z0, alpha, p, q), z0, alpha, T, rho, delta)
    assert abs(robust) <= band + 1e-3
    assert abs(paper) > abs(robust)
    # and without a disturbance the robust law is no slower than the paper's
    assert abs(_integrate(lambda z: robust_attractor_rate(z, alpha, p, q, rho, band), z0,
                          alpha, T, rho, lambda t: 0.0)) <= band
