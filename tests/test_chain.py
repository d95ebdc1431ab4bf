"""Chains of lines, arcs and helices given by their sizes, against paths built by hand."""

import numpy as np
import pytest

from pathfollow_drake.paths import Chain, CircularArc, CompositePath, StraightLine

X, Y, Z = np.eye(3)


def angle_about(T, a, b):
    """Angle that turns a into b about the unit vector T (both normal to T)."""
    return np.arctan2(np.cross(a, b) @ T, a @ b)


def turn_towards(T, U):
    """The chain's turn angle about T (from world +Z made normal to T, world +X if T is
    vertical) of the direction from T towards U."""
    up = Z - T[2] * T
    if np.linalg.norm(up) < 1e-9:
        up = X - T[0] * T
    n = U - (U @ T) * T
    return angle_about(T, up / np.linalg.norm(up), n / np.linalg.norm(n))


def junctions(chain):
    """(frame just before, frame at) every junction of the chain."""
    for s in chain.offsets[1:-1]:
        yield chain.frame(np.nextafter(s, -np.inf)), chain.frame(s)


def spatial_chain():
    return Chain([0.2, -0.1, 0.4], [1.0, 0.5, 0.1], [
        Chain.Line(0.3),
        Chain.Arc(0.4, 1.2, "left"),
        {"type": "Helix", "radius": 0.3, "pitch": 0.15, "turns": 1.25, "turn": "right"},
        Chain.Arc(0.25, 0.8, "up"),
        {"type": "Arc", "radius": 0.5, "angle": 0.6, "turn": 2.0},
        Chain.Line(0.2),
        Chain.Arc(0.35, 0.5, "down"),
    ], normal_angle=0.3)


def test_chain_junctions_are_continuous_and_lengths_add_up():
    chain = spatial_chain()
    assert len(chain.pieces) == 7
    for before, at in junctions(chain):
        for name in ("r", "T", "N1", "N2"):
            np.testing.assert_allclose(getattr(at, name), getattr(before, name), rtol=0,
                                       atol=1e-12, err_msg=name)
    helix_length = 2 * np.pi * 1.25 * np.hypot(0.3, 0.15 / (2 * np.pi))
    expected = 0.3 + 0.4 * 1.2 + helix_length + 0.25 * 0.8 + 0.5 * 0.6 + 0.2 + 0.35 * 0.5
    assert chain.length == pytest.approx(expected, rel=0, abs=1e-12)
    # Bishop transport on the whole chain, dN_i/ds = -k_i T (Eq. 11b-c), junctions included
    s = np.linspace(0.005, chain.length - 0.005, 400)
    f, fp, fm = chain.frame(s), chain.frame(s + 1e-6), chain.frame(s - 1e-6)
    for Np, Nm, k in ((fp.N1, fm.N1, f.k1), (fp.N2, fm.N2, f.k2)):
        away = np.min(np.abs(s[:, None] - chain.offsets[None, :]), axis=1) > 2e-6
        residual = (Np - Nm) / 2e-6 + k[:, None] * f.T
        assert np.abs(residual[away]).max() <= 1e-6
    # the initial normal follows the package rule, rotated by normal_angle
    T0 = np.array([1.0, 0.5, 0.1]) / np.linalg.norm([1.0, 0.5, 0.1])
    up = (Z - T0[2] * T0) / np.linalg.norm(Z - T0[2] * T0)
    assert angle_about(T0, up, chain.frame(0.0).N1) == pytest.approx(0.3, abs=1e-12)


@pytest.mark.parametrize("turn", ["left", "right"])
def test_line_arc_line_equals_the_path_built_by_hand(turn):
    start, heading, radius = np.array([0.5, -0.2, 0.3]), np.array([1.0, 1.0, 0.0]) / np.sqrt(2), 0.5
    chain = Chain(start, [1, 1, 0], [Chain.Line(1.0), Chain.Arc(radius, np.pi / 2, turn),
                                     Chain.Line(0.8)])
    side = np.cross(Z, heading) * (1 if turn == "left" else -1)  # towards the centre
    corner = start + heading
    center = corner + radius * side
    start_angle = np.arctan2(-side[1], -side[0])  # CircularArc's e1 is world +X
    sweep = np.pi / 2 if turn == "left" else -np.pi / 2  # counterclockwise about +Z: left
    arc = CircularArc(center, radius, normal=[0, 0, 1], start_angle=start_angle, sweep=sweep)
    exit_point = center + radius * heading
    hand = CompositePath([StraightLine(start, heading, length=1.0), arc,
                          StraightLine(exit_point, side, length=0.8)])
    assert chain.length == pytest.approx(hand.length, abs=1e-12)
    s = np.linspace(0.0, hand.length, 100)
    a, b = chain.frame(s), hand.frame(s)
    for name in ("r", "T", "N1", "N2", "k1", "k2"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-12,
                                   err_msg=name)
    assert [j for j, _ in chain.curvature_jumps] == pytest.approx([1.0, 1.0 + radius * np.pi / 2])


def test_closed_planar_chain_returns_with_its_normal():
    """A rounded rectangle: the tangent turns once round a great circle, whose holonomy
    (the area it encloses on the unit sphere, 2 pi) is no rotation at all."""
    quarter = Chain.Arc(0.3, np.pi / 2, "left")
    chain = Chain([1.0, 0.0, 0.4], [1, 0, 0], [Chain.Line(1.2), quarter, Chain.Line(0.7), quarter,
                                              Chain.Line(1.2), quarter, Chain.Line(0.7), quarter])
    f0, f1 = chain.frame(0.0), chain.frame(chain.length)
    np.testing.assert_allclose(f1.r, f0.r, atol=1e-12)
    np.testing.assert_allclose(f1.T, f0.T, atol=1e-12)
    np.testing.assert_allclose(f1.N1, f0.N1, atol=1e-12)
    np.testing.assert_allclose(f1.N2, f0.N2, atol=1e-12)
    assert chain.length == pytest.approx(2 * 1.2 + 2 * 0.7 + 4 * 0.3 * np.pi / 2, abs=1e-12)


def solid_angle(a, b, c):
    """Signed solid angle of the geodesic triangle abc (Van Oosterom and Strackee)."""
    return 2 * np.arctan2(a @ np.cross(b, c), 1 + a @ b + b @ c + c @ a)


def test_closed_spatial_chain_normal_rotates_by_the_holonomy():
    """Lines along X, Y, Z, d = -(1, 1, 1)/sqrt(3), joined by arcs of radius r.  An arc
    from a to b (angle theta) moves by r tan(theta / 2) (a + b), which closes the loop
    for the line lengths below.  The Bishop normal is parallel-transported along the
    tangent's path on the unit sphere, so after the loop it is turned about T by the
    solid angle that path encloses (Gauss-Bonnet), modulo 2 pi."""
    r, ld = 0.2, 1.0
    d = -np.ones(3) / np.sqrt(3)
    theta = np.arccos(Z @ d)  # Z -> d, and d -> X (the same angle)
    t = np.tan(theta / 2)
    lx = ld / np.sqrt(3) - r - r * t * (1 - 2 / np.sqrt(3))
    ly = ld / np.sqrt(3) - 2 * r + 2 * r * t / np.sqrt(3)
    displacement = (lx * X + ly * Y + lx * Z + ld * d + r * (X + Y) + r * (Y + Z)
                    + r * t * (Z + d) + r * t * (d + X))
    np.testing.assert_allclose(displacement, 0.0, atol=1e-15)  # the closure, by hand
    chain = Chain([0, 0, 0.5], X, [
        Chain.Line(lx), Chain.Arc(r, np.pi / 2, "left"), Chain.Line(ly),
        Chain.Arc(r, np.pi / 2, "up"), Chain.Line(lx),
        Chain.Arc(r, theta, turn_towards(Z, d)), Chain.Line(ld),
        Chain.Arc(r, theta, turn_towards(d, X))])
    f0, f1 = chain.frame(0.0), chain.frame(chain.length)
    np.testing.assert_allclose(f1.r, f0.r, atol=1e-12)
    np.testing.assert_allclose(f1.T, f0.T, atol=1e-12)
    holonomy = solid_angle(X, Y, Z) + solid_angle(X, Z, d)
    expected = (holonomy + np.pi) % (2 * np.pi) - np.pi
    assert abs(expected) > 0.5  # a real rotation (-pi/3)
    assert angle_about(f0.T, f0.N1, f1.N1) == pytest.approx(expected, abs=1e-12)
    assert angle_about(f0.T, f0.N2, f1.N2) == pytest.approx(expected, abs=1e-12)


def test_chain_pickles():
    import pickle

    chain = spatial_chain()
    copy = pickle.loads(pickle.dumps(chain))
    s = np.linspace(0, chain.length, 7)
    np.testing.assert_array_equal(copy.frame(s).N1, chain.frame(s).N1)


@pytest.mark.parametrize("start, heading, pieces, message", [
    ([0, 0, 0], [1, 0, 0], [Chain.Line(0.0)], r"chain piece 0 \(Line\): length must be positive"),
    ([0, 0, 0], [1, 0, 0], [Chain.Line(1), {"type": "Arc", "radius": -0.5, "angle": 1}],
     r"chain piece 1 \(Arc\): radius must be positive"),
    ([0, 0, 0], [1, 0, 0], [Chain.Helix(0.0, 0.1, 1)], r"piece 0 \(Helix\): radius must be pos"),
    ([0, 0, 0], [1, 0, 0], [Chain.Arc(0.5, 0.0)], r"piece 0 \(Arc\): angle must be positive"),
    ([0, 0, 0], [1, 0, 0], [{"type": "Spiral", "length": 1}], "piece 0: unknown type 'Spiral'"),
    ([0, 0, 0], [0, 0, 1], [Chain.Arc(0.5, 1.0, "left")],
     "turn 'left' is undefined where the tangent is vertical"),
    ([0, 0, 0], [1, 0, 0], [Chain.Arc(0.5, np.pi / 2, "up"), Chain.Arc(0.5, 1.0, "right")],
     r"piece 1 \(Arc\): turn 'right' is undefined where the tangent is vertical"),
    ([0, 0, 0], [1, 0, 0], [Chain.Arc(0.5, 1.0, "sideways")], "turn must be left, right, up"),
    ([0, 0, 0], [1, 0, 0], [Chain.Arc(0.5, 1.0, float("nan"))], "turn must be finite"),
    ([0, 0, 0], [1, 0, 0], [{"type": "Arc", "angle": 1}], r"piece 0 \(Arc\) needs radius"),
    ([0, 0, 0], [1, 0, 0], [{"type": "Line", "length": 1, "radius": 2}],
     r"piece 0 \(Line\) has no field radius"),
    ([0, 0, 0], [1, 0, 0], [], "at least one piece"),
    ([0, 0, 0], [0, 0, 0], [Chain.Line(1)], "heading must be non-zero"),
    ([0, 0], [1, 0, 0], [Chain.Line(1)], "start must be 3 numbers"),
])
def test_chain_bad_input(start, heading, pieces, message):
    with pytest.raises(ValueError, match=message) as err:
        Chain(start, heading, pieces)
    assert "\n" not in str(err.value)


def test_named_turns_are_angles_about_the_tangent():
    """left = -pi/2, right = pi/2, up = 0, down = pi about T from world +Z made normal."""
    heading = np.array([0.6, -0.8, 0.0])
    for name, angle in (("left", -np.pi / 2), ("right", np.pi / 2), ("up", 0.0),
                        ("down", np.pi)):
        by_name = Chain([0, 0, 0], heading, [Chain.Arc(0.5, 1.0, name)])
        by_angle = Chain([0, 0, 0], heading, [Chain.Arc(0.5, 1.0, angle)])
        np.testing.assert_allclose(by_name.frame(0.7).r, by_angle.frame(0.7).r, atol=1e-15)
    end = Chain([0, 0, 0], heading, [Chain.Arc(0.5, np.pi / 2, "left")]).frame(0.5 * np.pi / 2)
    np.testing.assert_allclose(end.T, np.cross(Z, heading), atol=1e-15)  # +90 deg seen from above
    np.testing.assert_allclose(end.r, 0.5 * heading + 0.5 * np.cross(Z, heading), atol=1e-15)
