"""gamma of eq (87) and eps_bar of eqs (12)-(13): checked against brute force, against the C++
laws, and by the defining properties (just above the number the condition fails somewhere,
just below it holds everywhere)."""
import argparse
import json
import math

import numpy as np
import pytest

import clutchctl
from clutchctl import _core, stability as S

MM = 1e-3
X1_MAX = 0.025


def violates(m, x1_ref, ratio, x):
    """True where (87) fails at x for alpha2/lambda2 = ratio."""
    lhs = np.abs(S.P_of(m, x1_ref) - S.P_of(m, x))
    rhs = 2 * ratio * m.A / m.M * np.abs(np.log((m.V0 + m.A * x) / (m.V0 + m.A * x1_ref)))
    return lhs <= rhs


# ------------------------------------------------------------------------------ gamma
@pytest.mark.parametrize("valveset", [1, 2])
@pytest.mark.parametrize("x1_ref_mm", [0.0, 5.0, 16.0, 25.0])
def test_gamma_at_reference_is_the_dense_brute_force_minimum(valveset, x1_ref_mm):
    m = S.model_snapshot(valveset)
    xr = x1_ref_mm * MM
    res = S.gamma_result(valveset, xr)
    x = np.linspace(0, X1_MAX, 1_000_001)
    x = x[np.abs(x - xr) > 1e-8]
    brute = (m.M * np.abs(S.P_of(m, xr) - S.P_of(m, x))
             / (2 * m.A * np.abs(np.log((m.V0 + m.A * x) / (m.V0 + m.A * xr))))).min()
    # The optimiser may only beat the grid by interpolating between its points.
    assert res.value <= brute * (1 + 1e-9)
    assert res.value >= brute * (1 - 1e-6)


@pytest.mark.parametrize("valveset", [1, 2])
def test_gamma_property_just_above_fails_just_below_holds(valveset):
    m = S.model_snapshot(valveset)
    xr = 5 * MM
    res = S.gamma_result(valveset, xr)
    x = np.linspace(0, X1_MAX, 200_001)
    x = np.union1d(x[np.abs(x - xr) > 1e-9], [res.x1_at])
    assert not violates(m, xr, res.value * (1 - 1e-4), x).any()
    assert violates(m, xr, res.value * (1 + 1e-4), x).any()


@pytest.mark.parametrize("valveset", [1, 2])
def test_min_over_reference_matches_pairwise_brute_force(valveset):
    m = S.model_snapshot(valveset)
    res = S.gamma_result(valveset)
    x = np.linspace(0, X1_MAX, 1201)
    P, u = S.P_of(m, x), np.log(m.V0 + m.A * x)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = m.M * np.abs(P[:, None] - P[None, :]) / (2 * m.A * np.abs(u[:, None] - u[None, :]))
    np.fill_diagonal(r, np.inf)
    brute = r.min()
    assert res.value <= brute
    assert res.value >= brute * (1 - 1e-3)
    # It is the minimum of gamma(x1*): no reference does better, the minimising one equals it.
    profile = S.gamma_profile(valveset, np.linspace(0, X1_MAX, 26))
    assert (profile >= res.value * (1 - 1e-12)).all()
    assert S.gamma(valveset, res.x1_ref) == pytest.approx(res.value, rel=1e-6)
    # ...and there the condition just above it fails for some x1 next to x1*.
    assert violates(m, res.x1_ref, res.value * (1 + 1e-3), np.array([res.x1_ref + 1e-6])).all()


def test_dP_is_the_derivative_of_P():
    m = S.model_snapshot(2)
    x = np.linspace(0.1 * MM, 24.9 * MM, 50)
    h = 1e-7
    fd = (S.P_of(m, x + h) - S.P_of(m, x - h)) / (2 * h)
    np.testing.assert_allclose(S.dP_of(m, x), fd, rtol=1e-6)


@pytest.mark.parametrize("valveset", [1, 2])
def test_paper_gamma_is_a_1mm_grid_with_P0_1bar(valveset):
    # The reading derived in docs/STABILITY.md: P0 = 1e5 Pa and x1, x1* on whole millimetres.
    # The paper's two decimals are the truncation of the value.
    res = S.gamma_result(valveset, P0=1e5, grid_step=1e-3)
    assert math.floor(res.value * 100) / 100 == pytest.approx(S.PAPER_GAMMA[valveset], abs=1e-9)
    # With the printed P0 the exact value is 1.5 to 2.2 % above the paper's.
    exact = S.gamma(valveset)
    assert 1.01 < exact / S.PAPER_GAMMA[valveset] < 1.03


def test_gamma_errors():
    with pytest.raises(ValueError, match="outside"):
        S.gamma(1, 30 * MM)
    with pytest.raises(ValueError, match="valveset"):
        S.gamma(3)
    with pytest.raises(TypeError, match="unknown model parameter"):
        S.gamma(1, Q=3)


# ---------------------------------------------------------------------------- eps_bar
def core_a_and_V1(cp, x1_ref, z, alpha1=None):
    """a(z) and V1(z) from the C++ laws, starting from the state that z maps to."""
    m = S.model_snapshot(cp.model)
    x1, x2, x3 = S.z_to_x(m, cp.gains, x1_ref, z)
    c = _core.backstepping_z(cp.model, cp.gains, x1, x2, x3, x1_ref)
    g = cp.gains
    a1 = g.alpha1 if alpha1 is None else alpha1
    v1 = 0.5 * (a1 * c.z1 ** 2 + g.beta1 * c.z2 ** 2 + g.lambda1 * c.z3 ** 2)
    return _core.a_of_z(cp.model, cp.gains, x1, c), v1, c


@pytest.mark.parametrize("valveset", [1, 2])
def test_vectorised_a_of_z_matches_the_scalar_binding(controller_preset):
    cp = controller_preset
    m = S.model_snapshot(cp.model)
    rng = np.random.default_rng(7)
    for _ in range(200):
        xr = rng.uniform(0, X1_MAX)
        z = rng.normal(size=3) * np.array([2e-4, 0.05, 0.01])
        a_cpp, _, c = core_a_and_V1(cp, xr, z)
        assert [c.z1, c.z2, c.z3] == pytest.approx(list(z), rel=1e-9, abs=1e-12)
        assert S.a_of_z(m, cp.gains, xr, *z) == pytest.approx(a_cpp, rel=1e-9, abs=1e-9)
    assert _core.V1(cp.gains, c) == pytest.approx(0.5 * (cp.gains.alpha1 * z[0] ** 2 + cp.gains.beta1 * z[1] ** 2 + cp.gains.lambda1 * z[2] ** 2))
    # The analytic gradient at z = 0 against central differences.
    xr = 5 * MM
    h = np.array([1e-9, 1e-7, 1e-6])
    fd = [(S.a_of_z(m, cp.gains, xr, *(h * e)) - S.a_of_z(m, cp.gains, xr, *(-h * e))) / (2 * h @ e)
          for e in np.eye(3)]
    np.testing.assert_allclose(S.grad_a0(m, cp.gains, xr), fd, rtol=1e-5)


def _eps_bar_case(cp, x1_ref_mm):
    """(model snapshot, gains, x1* [m], eps_bar's result, the bound R T0 Umax) of one case."""
    m = S.model_snapshot(cp.model)
    xr = x1_ref_mm * MM
    return m, cp.gains, xr, S.eps_bar_result(cp, xr), m.R * m.T0 * _core.rated_umax(cp.model)


@pytest.mark.parametrize("valveset,x1_ref_mm", [(1, 5.0), (1, 0.0), (2, 5.0), (2, 25.0)])
def test_eps_bar_is_the_largest_level_inside_omega1(controller_preset, x1_ref_mm):
    cp = controller_preset
    m, g, xr, res, U = _eps_bar_case(cp, x1_ref_mm)
    assert res.bound == pytest.approx(U)

    # At the minimiser (checked with the C++ laws): on the boundary, at level eps_bar.
    a, v1, _ = core_a_and_V1(cp, xr, res.z)
    assert abs(a) == pytest.approx(U, rel=1e-8)
    assert v1 == pytest.approx(res.value, rel=1e-9)
    assert 0 <= res.x[0] <= X1_MAX
    # A hair further out along the same ray is outside Omega1: eps_bar is not too small.
    a_out, _, _ = core_a_and_V1(cp, xr, np.array(res.z) * (1 + 1e-4))
    assert abs(a_out) > U

    # Every sampled state in the stroke with V1 < eps_bar is inside Omega1: not too large.
    rng = np.random.default_rng(11)
    n = 60_000
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    # Half uniform in the ellipsoid, half in the outer shell V1 in [0.995, 1) eps_bar.
    level = np.where(np.arange(n) < n // 2, rng.uniform(0, 1, n) ** (2 / 3), rng.uniform(0.995, 1, n))
    z = d * np.sqrt(2 * res.value * level)[:, None] / np.sqrt([g.alpha1, g.beta1, g.lambda1])
    keep = (z[:, 0] + xr >= 0) & (z[:, 0] + xr <= X1_MAX)
    z = z[keep]
    a_np = S.a_of_z(m, g, xr, z[:, 0], z[:, 1], z[:, 2])
    assert (np.abs(a_np) <= U).all()
    for zi in z[:300]:  # the same verdict from the C++ law on a subset
        assert abs(core_a_and_V1(cp, xr, zi)[0]) <= U


@pytest.mark.parametrize("valveset,x1_ref_mm", [(1, 5.0), (2, 1.0)])
def test_eps_bar_agrees_with_an_exact_2d_reduction_on_a_grid(controller_preset, x1_ref_mm):
    # a(z) = c(z1, z2) - (b + k) z3, so for given (z1, z2) the cheapest z3 that reaches
    # |a| = U costs lambda1 (max(0, U - |c|) / (b + k))^2 / 2: a 2-D brute force.
    cp = controller_preset
    m, g, xr, res, U = _eps_bar_case(cp, x1_ref_mm)
    s1, s2 = (3 * math.sqrt(2 * res.value / w) for w in (g.alpha1, g.beta1))
    Z1, Z2 = np.meshgrid(np.linspace(-s1, s1, 1201), np.linspace(-s2, s2, 1201))
    c = S.a_of_z(m, g, xr, Z1, Z2, 0.0)
    F = 0.5 * (g.alpha1 * Z1 ** 2 + g.beta1 * Z2 ** 2
               + g.lambda1 * (np.maximum(0, U - np.abs(c)) / (g.b + g.k)) ** 2)
    brute = F[(Z1 + xr >= 0)].min()
    assert res.value <= brute * (1 + 1e-9)
    assert res.value >= brute * (1 - 0.01)


def test_eps_bar_assumptions_move_it_as_expected():
    cp = clutchctl.controller_params(1)
    u16 = _core.mass_flow_from_lps(16.0)
    base = S.eps_bar_result(cp, 5 * MM)
    # The region is small (z1 ~ 0.1 mm), so a(z) is nearly linear there and eps_bar ~ Umax^2.
    assert base.value == pytest.approx(base.linearised, rel=0.05)
    assert S.eps_bar(cp, 5 * MM, umax=u16) / base.value == pytest.approx((16 / 14) ** 2, rel=0.01)
    # Larger alpha1 (eq 31's beta1 k^2 = 437.8) makes V1 grow faster in z1: a larger level fits.
    assert S.eps_bar(cp, 5 * MM, alpha1=437.772) > base.value
    # At x1* = 0 half of z1 is beyond the rest stop; the restriction can only raise eps_bar.
    lim, free = S.eps_bar_result(cp, 0.0), S.eps_bar_result(cp, 0.0, x1_limits=None)
    assert lim.value > free.value * 1.005
    assert free.z[0] < 0 <= lim.z[0]


def test_eps_bar_errors():
    with pytest.raises(ValueError, match="outside the stroke"):
        S.eps_bar(1, -1 * MM)
    with pytest.raises(TypeError, match="ControllerParams"):
        S.eps_bar("one", 5 * MM)


# --------------------------------------------------------------------------------- CLI
def run_cli(argv, capsys):
    ap = argparse.ArgumentParser(prog="clutchctl")
    S.register_cli(ap.add_subparsers(dest="cmd", required=True))
    args = ap.parse_args(argv)
    rc = args.fn(args)
    return rc, capsys.readouterr().out


def test_analyze_cli_json(capsys):
    rc, out = run_cli(["analyze", "--valveset", "2", "--x1-ref-mm", "5", "--json"], capsys)
    assert rc == 0
    d = json.loads(out)
    assert d["gamma"]["paper"] == 619.81
    assert d["gamma"]["min_over_x1_ref"]["value"] == pytest.approx(S.gamma(2), rel=1e-9)
    assert d["eps_bar"]["at_x1_ref"]["as_printed"]["value"] == pytest.approx(S.eps_bar(2, 5 * MM), rel=1e-3)
    # The x1* reported as matching the paper's eps_bar does match it.
    (x_match,) = d["eps_bar"]["x1_ref_matching_paper"]
    assert S.eps_bar(2, x_match) == pytest.approx(4.5e-7, rel=1e-3)


def test_analyze_cli_rejects_bad_reference(capsys):
    with pytest.raises(ValueError, match="--x1-ref-mm"):
        run_cli(["analyze", "--x1-ref-mm", "30"], capsys)
