"""Bishop-frame paths against closed forms and brute force."""

import numpy as np
import pytest

from pathfollow_drake.paths import (
    CircularArc,
    CompositePath,
    Helix,
    ParametricCurve,
    SplinePath,
    StraightLine,
)

WAYPOINTS = np.array([[0, 0, 0.2], [1, 0.5, 0.3], [2, 0.2, 0.6], [2.5, -0.8, 0.4],
                      [3.5, -1.0, 0.2], [4.0, 0.0, 0.5]])


def helix_u(u):
    u = np.asarray(u, dtype=float)
    return np.stack([0.5 * np.cos(u), 0.5 * np.sin(u), 0.3 * u / (2 * np.pi)], axis=-1)


def helix_du(u):
    u = np.asarray(u, dtype=float)
    return np.stack([-0.5 * np.sin(u), 0.5 * np.cos(u), 0.3 / (2 * np.pi) + 0 * u], axis=-1)


def helix_ddu(u):
    u = np.asarray(u, dtype=float)
    return np.stack([-0.5 * np.cos(u), -0.5 * np.sin(u), 0 * u], axis=-1)


def lissajous(u):
    return np.array([np.sin(u), np.sin(2 * u) / 2, 0.3 * np.cos(3 * u)])


def line_arc_line():
    a = StraightLine([0, 0, 0.3], [1, 0, 0], length=1.0)
    arc = CircularArc([1, 0.5, 0.3], 0.5, normal=[0, 0, 1], start_angle=-np.pi / 2, sweep=np.pi / 2)
    b = StraightLine([1.5, 0.5, 0.3], [0, 1, 0], length=1.0)
    return CompositePath([a, arc, b])


def curvature_reference(name, path, s):
    """|r' x r''| / |r'|^3 from the curve's own definition, not from the frame."""
    if name == "line":
        return np.zeros_like(s)
    if name == "arc":
        return np.full_like(s, 1 / path.radius)
    if name in ("helix", "helix_numeric"):
        return np.full_like(s, 0.5 / (0.5**2 + (0.3 / (2 * np.pi)) ** 2))
    if name == "spline":
        u = path.parameter(s)
        d1, d2 = path._spline(u, 1), path._spline(u, 2)
    elif name == "lissajous":
        u = path.parameter(s)
        d1 = np.stack([np.cos(u), np.cos(2 * u), -0.9 * np.sin(3 * u)], axis=-1)
        d2 = np.stack([-np.sin(u), -2 * np.sin(2 * u), -2.7 * np.cos(3 * u)], axis=-1)
    elif name == "composite":
        return np.where((s > 1.0) & (s < 1 + np.pi / 4), 2.0, 0.0)
    return np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3


PATHS = {
    "line": lambda: StraightLine([1, 0.1, 0.15], [1, 1, 0.05]),
    "arc": lambda: CircularArc([0.2, -0.1, 0.5], 0.7, normal=[0.3, -0.2, 1.0], start_angle=0.4,
                               sweep=4.0),
    "helix": lambda: Helix([0, 0, 0], 0.5, 0.3, 2.0),
    "helix_numeric": lambda: ParametricCurve(helix_u, (0, 4 * np.pi), dr=helix_du, ddr=helix_ddu),
    "spline": lambda: SplinePath(WAYPOINTS),
    "lissajous": lambda: ParametricCurve(lissajous, (0.0, 6.0)),
    "composite": line_arc_line,
}


@pytest.fixture(scope="module", params=list(PATHS))
def named_path(request):
    return request.param, PATHS[request.param]()


def test_frame_is_bishop(named_path):
    name, path = named_path
    L = path.length if path.is_finite else 5.0
    s = np.linspace(0.01, L - 0.01, 101)
    f = path.frame(s)
    S = f.S
    eye = np.einsum("nji,njk->nik", S, S)
    np.testing.assert_allclose(eye, np.broadcast_to(np.eye(3), eye.shape), atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(S), 1.0, atol=1e-9)
    # parallel transport, dN_i/ds = -k_i T (Eq. 11b-c), and dT/ds = k1 N1 + k2 N2 (Eq. 11a)
    h = 1e-5
    fp, fm = path.frame(s + h), path.frame(s - h)
    for Np, Nm, k in ((fp.N1, fm.N1, f.k1), (fp.N2, fm.N2, f.k2)):
        residual = (Np - Nm) / (2 * h) + k[:, None] * f.T
        assert np.abs(residual).max() <= 1e-6
    dT = (fp.T - fm.T) / (2 * h)
    np.testing.assert_allclose(dT, f.k1[:, None] * f.N1 + f.k2[:, None] * f.N2, atol=1e-6)
    dr = (fp.r - fm.r) / (2 * h)
    np.testing.assert_allclose(dr, f.T, atol=1e-8)
    np.testing.assert_allclose(np.hypot(f.k1, f.k2), curvature_reference(name, path, s), atol=1e-7)


def test_default_initial_normal_and_rotation():
    T0 = np.array([1.0, 1.0, 0.05]) / np.linalg.norm([1.0, 1.0, 0.05])
    line = StraightLine([1, 0.1, 0.15], [1, 1, 0.05])
    expected = np.array([0, 0, 1.0]) - T0[2] * T0
    expected /= np.linalg.norm(expected)
    f = line.frame(0.0)
    np.testing.assert_allclose(f.N1, expected, atol=1e-15)
    np.testing.assert_allclose(f.N2, np.cross(T0, expected), atol=1e-15)
    vertical = StraightLine([0, 0, 0], [0, 0, 2])
    np.testing.assert_allclose(vertical.frame(1.0).N1, [1, 0, 0], atol=1e-15)
    rotated = StraightLine([1, 0.1, 0.15], [1, 1, 0.05], normal_angle=np.pi / 2)
    np.testing.assert_allclose(rotated.frame(0.0).N1, f.N2, atol=1e-15)
    spline = SplinePath(WAYPOINTS, normal_angle=0.3)
    g = spline.frame(0.0)
    default = np.array([0, 0, 1.0]) - g.T[2] * g.T
    default /= np.linalg.norm(default)
    assert g.N1 @ default == pytest.approx(np.cos(0.3), abs=1e-12)


def test_line_frame_is_constant():
    line = StraightLine([1, 0.1, 0.15], [1, 1, 0.05])
    f = line.frame(np.linspace(-2, 30, 9))
    for v in (f.T, f.N1, f.N2):
        np.testing.assert_allclose(v, np.broadcast_to(v[0], v.shape), atol=0)
    np.testing.assert_array_equal(f.k1, 0.0)
    np.testing.assert_array_equal(f.k2, 0.0)


def test_arc_normal_development_is_constant():
    arc = PATHS["arc"]()
    f = arc.frame(np.linspace(0, arc.length, 50))
    np.testing.assert_allclose(f.k1, f.k1[0], atol=1e-12)
    np.testing.assert_allclose(f.k2, f.k2[0], atol=1e-12)
    assert np.hypot(f.k1[0], f.k2[0]) == pytest.approx(1 / 0.7, rel=1e-12)


def analytic_helix_bishop(helix, s):
    """Frenet frame rotated about T by -integral(torsion ds), aligned with N1(0)."""
    T, N, B = helix.frenet(s)
    a = -(helix.torsion * s)[:, None]
    # rotation about T by a: N -> cos(a) N + sin(a) B
    N1f = np.cos(a) * N + np.sin(a) * B
    N2f = np.cross(T, N1f)
    _, N0, B0 = helix.frenet(0.0)  # at s = 0 the rotation is zero
    f0 = helix.frame(0.0)
    c0 = np.arctan2(f0.N1 @ B0[0], f0.N1 @ N0[0])  # the constant initial rotation
    N1 = np.cos(c0) * N1f + np.sin(c0) * N2f
    N2 = -np.sin(c0) * N1f + np.cos(c0) * N2f
    return T, N1, N2


@pytest.mark.parametrize("kind", ["closed_form", "numeric"])
def test_helix_matches_analytic_bishop_frame(kind):
    helix = Helix([0, 0, 0], 0.5, 0.3, 2.0)
    path = helix if kind == "closed_form" else PATHS["helix_numeric"]()
    s = np.linspace(0, helix.length * 0.999, 200)
    T, N1, N2 = analytic_helix_bishop(helix, s)
    f = path.frame(s)
    np.testing.assert_allclose(f.T, T, atol=1e-8)
    np.testing.assert_allclose(f.N1, N1, atol=1e-8)
    np.testing.assert_allclose(f.N2, N2, atol=1e-8)
    # the rotation really is about T by -torsion*s: the N1 (Frenet) angle drifts
    Tn, N, B = helix.frenet(s)
    angle = np.unwrap(np.arctan2(_rows(f.N1, B), _rows(f.N1, N)))
    np.testing.assert_allclose(angle - angle[0], -helix.torsion * s, atol=1e-8)


def _rows(a, b):
    return np.einsum("ij,ij->i", a, b)


def test_numeric_frame_is_fourth_order():
    helix = Helix([0, 0, 0], 0.5, 0.3, 2.0)
    s_end = 0.99 * helix.length
    _, N1_ref, _ = analytic_helix_bishop(helix, np.array([s_end]))
    errors = []
    for step in (0.2, 0.1, 0.05):
        c = ParametricCurve(helix_u, (0, 4 * np.pi), dr=helix_du, ddr=helix_ddu, frame_step=step)
        errors.append(np.linalg.norm(c.frame(s_end).N1 - N1_ref[0]))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    print("RK4 errors", errors, "ratios", ratios)
    for ratio in ratios:
        assert 12.0 < ratio < 20.0


def test_bishop_frame_is_continuous_through_inflection():
    """y = x^3 has an inflection at x = 0 where the Frenet normal flips."""
    curve = ParametricCurve(lambda u: np.array([u, u**3, 0.0]), (-1.0, 1.0),
                            dr=lambda u: np.array([1.0, 3 * u**2, 0.0]),
                            ddr=lambda u: np.array([0.0, 6 * u, 0.0]))
    s0 = curve.length / 2  # u = 0 by symmetry
    assert abs(curve.parameter(s0)) < 1e-9
    eps = 1e-3
    f = curve.frame(np.array([s0 - eps, s0 + eps]))
    assert np.linalg.norm(f.N1[1] - f.N1[0]) < 1e-4
    assert np.linalg.norm(f.N2[1] - f.N2[0]) < 1e-4
    # the Frenet normal flips: its in-plane normal has the sign of the curvature
    frenet = []
    for u in (-1e-3, 1e-3):
        d1 = np.array([1.0, 3 * u**2, 0.0])
        d2 = np.array([0.0, 6 * u, 0.0])
        n = d2 - (d2 @ d1) / (d1 @ d1) * d1
        frenet.append(n / np.linalg.norm(n))
    assert frenet[0] @ frenet[1] < -0.99
    # the Bishop development changes sign smoothly instead
    k = curve.frame(np.linspace(s0 - 0.1, s0 + 0.1, 21))
    kn = np.where(np.abs(k.k1) > np.abs(k.k2), k.k1, k.k2)
    assert kn[0] * kn[-1] < 0


def test_spline_through_waypoints_unit_speed_and_c2():
    path = SplinePath(WAYPOINTS)
    s_w = path.waypoint_arc_lengths()
    np.testing.assert_allclose(path.frame(s_w).r, WAYPOINTS, atol=1e-9)
    s = np.linspace(0.001, path.length - 0.001, 500)
    h = 1e-5
    speed = np.linalg.norm((path.position(s + h) - path.position(s - h)) / (2 * h), axis=1)
    np.testing.assert_allclose(speed, 1.0, atol=1e-8)
    # C2: dT/ds is continuous through the interior waypoints
    for sk in s_w[1:-1]:
        left, right = path.frame(sk - 1e-7), path.frame(sk + 1e-7)
        kl = left.k1 * left.N1 + left.k2 * left.N2
        kr = right.k1 * right.N1 + right.k2 * right.N2
        assert np.linalg.norm(kl - kr) < 1e-5


def test_arc_length_is_accurate():
    """Arc length of a full ellipse against scipy's complete elliptic integral."""
    from scipy.special import ellipe

    a, b = 2.0, 1.0
    curve = ParametricCurve(lambda u: np.array([a * np.cos(u), b * np.sin(u), 0.0]), (0, 2 * np.pi),
                            dr=lambda u: np.array([-a * np.sin(u), b * np.cos(u), 0.0]),
                            ddr=lambda u: np.array([-a * np.cos(u), -b * np.sin(u), 0.0]))
    exact = 4 * a * ellipe(1 - (b / a) ** 2)
    assert curve.length == pytest.approx(exact, rel=1e-9)


def brute_force(path, p, lo, hi, n=100_001):
    s = np.linspace(lo, hi, n)
    d = np.linalg.norm(path.frame(s).r - p, axis=1)
    i = int(np.argmin(d))
    return s[i], d[i]


def test_projection_matches_brute_force(named_path):
    name, path = named_path
    rng = np.random.default_rng(11)
    L = path.length if path.is_finite else 6.0
    for _ in range(8):
        s_true = rng.uniform(0.05 * L, 0.95 * L)
        f = path.frame(s_true)
        p = f.r + rng.normal(scale=0.08, size=3)
        s = path.project(p)
        s_bf, d_bf = brute_force(path, p, -0.5 if not path.is_finite else 0.0, L)
        d = np.linalg.norm(p - path.position(s))
        assert d <= d_bf + 1e-10
        assert abs(s - s_bf) < 2e-3 * max(1.0, L) or abs(d - d_bf) < 1e-9
        # orthogonal projection: d1 = <T, p - r> = 0 (Eq. 16)
        assert abs(path.frame(s).T @ (p - path.position(s))) < 1e-9


def test_projection_beyond_the_ends():
    arc = CircularArc([0, 0, 0], 1.0, sweep=np.pi / 2)  # from (1,0,0) to (0,1,0)
    p = np.array([1.2, -0.5, 0.1])  # behind the start, along -T(0)
    s = arc.project(p)
    assert s == pytest.approx(-0.5, abs=1e-12)
    f = arc.frame(s)
    np.testing.assert_allclose(f.r, [1.0, -0.5, 0.0], atol=1e-12)
    assert f.k1 == 0 and f.k2 == 0
    beyond = arc.project(np.array([-0.3, 1.4, 0.0]))
    assert beyond == pytest.approx(arc.length + 0.3, abs=1e-12)


def test_projection_at_circle_centre_raises():
    arc = CircularArc([0.3, 0.2, 0.1], 0.5, sweep=np.pi)
    with pytest.raises(ValueError, match="not unique|centre of curvature"):
        arc.project([0.3, 0.2, 0.1])
    full = CircularArc([0, 0, 0], 1.0, sweep=2 * np.pi - 0.01)
    with pytest.raises(ValueError, match="not unique|centre of curvature"):
        full.project([0, 0, 0])


def test_projection_of_symmetric_point_is_not_unique():
    spline = SplinePath([[-1, 1, 0], [0, 0, 0], [1, 1, 0]], bc_type="natural")
    # x = 0 is a symmetry plane; a point far above the apex on it is closest to two points
    with pytest.raises(ValueError, match="not unique"):
        spline.project([0, 3.0, 0])


def test_hinted_projection_stays_on_its_branch():
    hairpin = CompositePath([
        StraightLine([0, 0, 0.3], [1, 0, 0], length=2.0),
        CircularArc([2, 0.1, 0.3], 0.1, start_angle=-np.pi / 2, sweep=np.pi),
        StraightLine([2, 0.2, 0.3], [-1, 0, 0], length=2.0),
    ])
    p = np.array([1.0, 0.12, 0.3])  # a bit closer to the return branch (y = 0.2)
    s_global = hairpin.project(p)
    assert s_global > 2.0 + np.pi * 0.1  # global: the return branch
    s_local = hairpin.project(p, s_hint=1.0)
    assert s_local == pytest.approx(1.0, abs=1e-12)  # hinted: stays on the outgoing branch
    np.testing.assert_allclose(hairpin.position(s_local), [1.0, 0.0, 0.3], atol=1e-12)


def test_composite_junctions_and_curvature_jumps():
    path = line_arc_line()
    jumps = path.curvature_jumps
    assert [round(s, 12) for s, _ in jumps] == [1.0, round(1 + np.pi / 4, 12)]
    np.testing.assert_allclose([j for _, j in jumps], [2.0, 2.0], atol=1e-12)
    # the frame is continuous through the junctions
    for s, _ in jumps:
        a, b = path.frame(s - 1e-9), path.frame(s + 1e-9)
        for u, v in ((a.T, b.T), (a.N1, b.N1), (a.N2, b.N2)):
            assert np.linalg.norm(u - v) < 1e-8
    with pytest.raises(ValueError, match="junction 1: positions differ"):
        CompositePath([StraightLine([0, 0, 0], [1, 0, 0], length=1.0),
                       StraightLine([1.1, 0, 0], [1, 0, 0], length=1.0)])
    with pytest.raises(ValueError, match="junction 1: tangents differ"):
        CompositePath([StraightLine([0, 0, 0], [1, 0, 0], length=1.0),
                       StraightLine([1, 0, 0], [1, 1, 0], length=1.0)])


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: SplinePath([[0, 0, 0]]), "at least 2 distinct"),
        (lambda: SplinePath([[1, 1, 1], [1, 1, 1]]), "at least 2 distinct"),
        (lambda: SplinePath([[0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0]]), "waypoints 1 and 2"),
        (lambda: SplinePath([[0, 0, 0], [1, np.nan, 0]]), "finite"),
        (lambda: SplinePath([[0, 0], [1, 0]]), r"\(n, 3\)"),
        (lambda: StraightLine([0, 0, 0], [0, 0, 0]), "direction must be non-zero"),
        (lambda: StraightLine([0, np.inf, 0], [1, 0, 0]), "r0 must be finite"),
        (lambda: CircularArc([0, 0, 0], -1.0), "radius must be positive"),
        (lambda: CircularArc([0, 0, 0], 1.0, sweep=0.0), "sweep must be non-zero"),
        (lambda: Helix([0, 0, 0], 0.5, 0.1, 0.0), "turns must be positive"),
        (lambda: ParametricCurve(lambda u: np.array([u**3, u**2, 0.0]), (-1, 1)), "cusp"),
        (lambda: ParametricCurve(lambda u: np.array([u, 1 / (u - 0.5), 0.0]), (0, 1)),
         "could not be evaluated"),
        (lambda: ParametricCurve(lambda u: np.array([u, np.log(u - 0.5), 0.0]), (0, 1)),
         "non-finite"),
        (lambda: ParametricCurve(lambda u: np.array([u, 0, 0.0]), (1, 0)), "u0 < u1"),
        (lambda: ParametricCurve("not a function", (0, 1)), "callable"),
        (lambda: CompositePath([StraightLine([0, 0, 0], [1, 0, 0])]), "infinite length"),
    ],
)
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_bad_input(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_curvature_derivative_matches_finite_difference(named_path):
    name, path = named_path
    L = path.length if path.is_finite else 5.0
    # away from composite junctions, where k jumps
    s = np.linspace(0.03, L - 0.03, 41)
    if name == "composite":
        s = s[np.all(np.abs(s[:, None] - np.array([1.0, 1 + np.pi / 4])) > 0.01, axis=1)]
    h = 1e-4
    f, fp, fm = path.frame(s), path.frame(s + h), path.frame(s - h)
    # relative to the size of dk; a curve known only through r(u) (finite differences
    # for all derivatives) has a less accurate third derivative
    scale = max(1.0, np.abs(f.dk1).max(), np.abs(f.dk2).max())
    tol = (1e-5 if name == "lissajous" else 1e-6) * scale
    np.testing.assert_allclose(f.dk1, (fp.k1 - fm.k1) / (2 * h), atol=tol)
    np.testing.assert_allclose(f.dk2, (fp.k2 - fm.k2) / (2 * h), atol=tol)
    if name == "helix":
        # (k1, k2) turns at the torsion rate: dk1 = -tau k2, dk2 = tau k1
        np.testing.assert_allclose(f.dk1, -path.torsion * f.k2, atol=1e-12)
        np.testing.assert_allclose(f.dk2, path.torsion * f.k1, atol=1e-12)


def test_single_s_equals_vectorized(named_path):
    """frame(s) for one s (fast paths included) is the vectorized frame."""
    name, path = named_path
    L = path.length if path.is_finite else 5.0
    s = np.array([-0.2, 0.0, 0.37 * L, L, L + 0.3])
    f = path.frame(s)
    for i, x in enumerate(s):
        g = path.frame(float(x))
        for a, b in zip(g, f):
            np.testing.assert_allclose(a, np.asarray(b)[i], rtol=0, atol=1e-13)
