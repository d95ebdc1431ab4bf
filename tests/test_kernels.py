"""The compiled kernels against the plain formulas of the paper, written out here.

The references are independent of the kernels: the end-effector of the paper's robot
(Sec. 2) and its Jacobians as sympy closed forms, Eq. 27 with numpy's pseudo-inverse,
its time derivative by central differences along the motion, LAPACK's SVD, and the
array (numpy/scipy) evaluation of a spline's Bishop frame.
"""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from pathfollow_drake.paths import CircularArc, Helix, ParametricCurve, SplinePath, StraightLine
from pathfollow_drake.robot import kernels as robot_kernels
from pathfollow_drake.systems.controller import kernels as law_kernels
from pathfollow_drake.systems.planner import kernels as plan_kernels
from pathfollow_drake.systems.planner import orientation_kernels

from derivation import ROBOT, gbar, gbar_dot

ROOT = Path(__file__).resolve().parents[1]


def _closed_form_kinematics():
    """p(q) (SPEC Sec. 2), dp/dq, the angular-velocity Jacobian of link 3 and
    d/dt dp/dq along qdot, as numpy functions."""
    q = sp.symbols("x y phi thR thL q1 q2 q3")
    qd = sp.symbols("xd yd phid thRd thLd q1d q2d q3d")
    x, y, phi, _, _, q1, q2, q3 = q
    l, h, l2, l3 = (sp.nsimplify(ROBOT[k]) for k in ("l", "h", "l2", "l3"))
    reach = l2 + l3 * sp.cos(q3)
    p = sp.Matrix([x + l * sp.cos(phi) + reach * sp.cos(phi + q1),
                   y + l * sp.sin(phi) + reach * sp.sin(phi + q1),
                   h + q2 + l3 * sp.sin(q3)])
    Jv = p.jacobian(q)
    Jv_dot = sum((Jv.diff(qk) * qdk for qk, qdk in zip(q, qd)), sp.zeros(3, 8))
    ez = sp.Matrix([0, 0, 1])
    axis3 = sp.Matrix([sp.sin(phi + q1), -sp.cos(phi + q1), 0])  # q3 > 0 raises the tip
    zero = sp.zeros(3, 1)
    Jw = sp.Matrix.hstack(zero, zero, ez, zero, zero, ez, zero, axis3)
    return (sp.lambdify([q], p), sp.lambdify([q], Jv), sp.lambdify([q], Jw),
            sp.lambdify([q, qd], Jv_dot))


P, JV, JW, JV_DOT = _closed_form_kinematics()
R, HALF_TRACK = ROBOT["R"], ROBOT["L"]


def _state(rng):
    q = np.array([0.5, 0.1, 0.3, 0.0, 0.0, np.pi / 4, 0.5, -np.pi / 2])
    return q + 0.2 * rng.standard_normal(8), 0.5 * rng.standard_normal(5)


def test_cholesky_solve_and_smallest_singular_value():
    rng = np.random.default_rng(3)
    for n in (3, 5, 8):
        B = rng.standard_normal((n, n))
        A = B @ B.T + 0.1 * np.eye(n)
        b = rng.standard_normal(n)
        x, ok = plan_kernels.cholesky_solve(A, b)
        assert ok
        np.testing.assert_allclose(A @ x, b, rtol=0, atol=1e-12 * np.abs(b).max())
    _, ok = plan_kernels.cholesky_solve(np.array([[1.0, 2.0], [2.0, 1.0]]), np.ones(2))
    assert not ok
    for scale in (1.0, 1e-4):  # well conditioned, and close to rank 2 (LAPACK branch)
        L = rng.standard_normal((3, 5))
        L[2] = L[1] + scale * rng.standard_normal(5)
        expected = np.linalg.svd(L, compute_uv=False)[-1]
        assert plan_kernels.smallest_singular_value(L @ L.T) == pytest.approx(expected, rel=1e-7)


def test_chain_walk_equals_closed_form_rate_of_the_jacobian():
    """d/dt dp/dq (chain walk of the spatial Jacobian) and J*' (Eq. 26) equal the time
    derivative of the closed-form Jacobian of the paper's robot."""
    rng = np.random.default_rng(4)
    for _ in range(5):
        q, z = _state(rng)
        Gb = gbar(q[2], R, HALF_TRACK, 3)
        qdot = Gb @ z
        Jv, Jw = np.array(JV(q), dtype=float), np.array(JW(q), dtype=float)
        expected = np.array(JV_DOT(q, qdot), dtype=float)
        np.testing.assert_allclose(robot_kernels.ee_jacobian_dot(Jw, Jv, qdot), expected,
                                   rtol=0, atol=1e-13)
        J_star_dot = expected @ Gb + Jv @ gbar_dot(q[2], qdot[2], R, 3)
        np.testing.assert_allclose(plan_kernels.j_star_dot(Jw, Jv, Gb, qdot), J_star_dot,
                                   rtol=0, atol=1e-13)


def _frame_vector(path, s):
    f = path.frame(s)
    return np.concatenate([f.r, f.T, f.N1, f.N2, [f.k1, f.k2, f.dk1, f.dk2]])


def _eq27(path, q, s, desired, Kk):
    """Eq. 27 written out: z_ref = pinv(F J*) (xi_d' - Kk (xi - xi_d)), Eqs. 15, 24-26."""
    f = path.frame(s)
    p = np.array(P(q), dtype=float).ravel()
    d = np.array([f.T, f.N1, f.N2]) @ (p - f.r)  # Eq. 15
    margin = 1.0 - f.k1 * d[1] - f.k2 * d[2]
    F = np.array([f.T / margin, f.N1, f.N2])  # Eq. 24-25
    L = F @ np.array(JV(q), dtype=float) @ gbar(q[2], R, HALF_TRACK, 3)  # Eq. 26
    xi = np.array([s, d[1], d[2]])
    return np.linalg.pinv(L) @ (desired[3:6] - Kk @ (xi - desired[0:3])), xi, d, margin, L


def _plan(Jw, Jv, Gb, q, z, frame, xi, d1, margin, desired, Kk, gamma):
    """plan_kernels.kinematic_plan in the paper's case: W = I, no limits, kappa = 1."""
    limits, options = plan_kernels.unlimited_table(5)
    return plan_kernels.kinematic_plan(Jw, Jv, Gb, q[3:], z, True, frame, xi, d1, margin,
                                       desired, 1.0, Kk, gamma, limits, options, np.eye(3),
                                       orientation_kernels.free_orientation())


# an arc (k1, k2 constant) and a helix (the Bishop curvatures turn: dk1, dk2 != 0) through
# the reach of the states of _state
PLAN_PATHS = [
    pytest.param(lambda: CircularArc(center=[1.0, 0.5, 0.6], radius=0.8, normal=[0.2, 0.1, 1.0],
                                     sweep=3.0), id="arc"),
    pytest.param(lambda: Helix(center=[1.1, 0.45, 0.3], radius=0.25, pitch=0.5, turns=1.5),
                 id="helix"),
]


@pytest.mark.parametrize("make", PLAN_PATHS)
def test_kinematic_plan_is_eq27_and_its_exact_rate(make):
    """z_ref equals Eq. 27 with a pseudo-inverse; z_ref' equals the central difference of
    Eq. 27 along q' = Gbar z, s' = (T^T p' + gamma d1) / margin (stabilised Eq. 20) and
    the desired profile's own motion; sigma_min is the SVD's."""
    path = make()
    Kk, gamma = np.diag([100.0, 80.0, 60.0]), 20.0
    rng = np.random.default_rng(5)
    tail = 10
    for _ in range(3):
        q, z = _state(rng)
        s = path.project(np.array(P(q), dtype=float).ravel()) + 0.01  # d1 != 0
        desired = np.r_[s - 0.05, 0.02, -0.01, 0.1, 0.0, 0.0, 0.01, 0.0, 0.0]
        z_ref, xi, d, margin, L = _eq27(path, q, s, desired, Kk)
        assert margin > 0.2
        Gb = gbar(q[2], R, HALF_TRACK, 3)
        Jv, Jw = np.array(JV(q), dtype=float), np.array(JW(q), dtype=float)
        out = _plan(Jw, Jv, Gb, q, z, _frame_vector(path, s), xi, d[0], margin, desired, Kk,
                    gamma)
        np.testing.assert_allclose(out[:5], z_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(out[tail:tail + 3], xi - desired[:3], rtol=0, atol=1e-15)
        assert out[tail + plan_kernels.PLAN_SIGMA_MIN] == pytest.approx(
            np.linalg.svd(L, compute_uv=False)[-1], rel=1e-10)
        assert out[tail + plan_kernels.PLAN_OK] == 1.0 and out[tail + plan_kernels.PLAN_SCALE] == 1.0
        assert out[tail + plan_kernels.PLAN_KAPPA_DOT] == 0.0
        # the exact rate against a central difference along the motion
        qdot = Gb @ z
        p_dot = np.array(JV(q), dtype=float) @ qdot
        s_dot = (path.frame(s).T @ p_dot + gamma * d[0]) / margin
        h = 1e-5

        def plan_at(t):
            xi_d = desired[0:3] + t * desired[3:6] + 0.5 * t * t * desired[6:9]
            moved = np.r_[xi_d, desired[3:6] + t * desired[6:9], desired[6:9]]
            return _eq27(path, q + t * qdot, s + t * s_dot, moved, Kk)[0]

        rate = (plan_at(h) - plan_at(-h)) / (2 * h)
        np.testing.assert_allclose(out[5:10], rate, rtol=1e-6,
                                   atol=1e-6 * np.abs(rate).max())


def test_path_jacobian_rate_is_the_derivative_of_l_and_xi_on_a_helix():
    """L' = F' J* + F J*' and xi' (Eqs. 20, 22, 24-26) against central differences of
    L = F J* and of xi along the motion, on a helix: its Bishop curvatures k1, k2 turn
    (dk_i/ds != 0), so the margin's rate has its dk terms and F's first row feels them."""
    path = Helix(center=[1.1, 0.45, 0.3], radius=0.25, pitch=0.5, turns=1.5)
    rng = np.random.default_rng(8)
    gamma = 20.0
    checked_dk = 0.0
    for _ in range(4):
        q, z = _state(rng)
        s = path.project(np.array(P(q), dtype=float).ravel()) + 0.01
        f = path.frame(s)
        checked_dk = max(checked_dk, np.hypot(f.dk1, f.dk2))
        Gb = gbar(q[2], R, HALF_TRACK, 3)
        qdot = Gb @ z
        Jv, Jw = np.array(JV(q), dtype=float), np.array(JW(q), dtype=float)
        _, xi, d, margin, L = _eq27(path, q, s, np.zeros(9), np.eye(3))
        s_dot = (f.T @ (Jv @ qdot) + gamma * d[0]) / margin
        frame = _frame_vector(path, s)
        F = np.array([f.T / margin, f.N1, f.N2])
        L_dot, xi_dot = plan_kernels.path_jacobian_rate(Jw, Jv, Gb, frame, xi, d[0], margin, F,
                                                        Jv @ Gb, z, gamma)
        h = 1e-5
        moved = [_eq27(path, q + t * qdot, s + t * s_dot, np.zeros(9), np.eye(3))
                 for t in (h, -h)]
        np.testing.assert_allclose(L_dot, (moved[0][4] - moved[1][4]) / (2 * h),
                                   rtol=0, atol=1e-6 * np.abs(L_dot).max())
        np.testing.assert_allclose(xi_dot, (moved[0][1] - moved[1][1]) / (2 * h),
                                   rtol=0, atol=1e-7)
    assert checked_dk > 1.0  # the dk terms are really there


def test_sliding_surface_and_torque_are_eqs_31_to_37():
    rng = np.random.default_rng(6)
    z, z_ref, z_ref_dot, e, forces = (rng.standard_normal(5) for _ in range(5))
    Lam, K = np.full(5, 0.1), np.array([10.0, 10.0, 5.0, 5.0, 1.0])
    Kd = 200.0 * np.eye(5) + np.diag(np.ones(4), 1) + np.diag(np.ones(4), -1)
    e_z, sigma, z_dyn, z_dyn_dot = law_kernels.sliding_surface(z, z_ref, z_ref_dot, e, Lam)
    np.testing.assert_array_equal(e_z, z - z_ref)  # Eq. 31
    np.testing.assert_allclose(sigma, z - z_ref + 0.1 * e, rtol=1e-15)  # Eq. 35
    np.testing.assert_allclose(z_dyn, z_ref - 0.1 * e, rtol=1e-15)  # Eq. 37
    np.testing.assert_allclose(z_dyn_dot, z_ref_dot - 0.1 * (z - z_ref), rtol=1e-15)
    tau = law_kernels.sliding_mode_torque(forces, sigma, Kd, K, 0.0)  # Eq. 34, B* = I
    np.testing.assert_allclose(tau, forces - Kd @ sigma - K * np.sign(sigma), rtol=1e-14)
    phi = 0.05
    tau = law_kernels.sliding_mode_torque(forces, sigma, Kd, K, phi)
    np.testing.assert_allclose(tau, forces - Kd @ sigma - K * np.clip(sigma / phi, -1, 1),
                               rtol=1e-14)

    # the fused pass before the inverse dynamics: the same rows, and the polarization
    # arguments v +- u, +-2 Gbar' w (w = z_dyn) of a differential drive at heading phi
    R, L, heading = 0.1, 0.25, 0.7
    Gbar = np.zeros((8, 5))
    Gbar[:5, :2] = [[R / 2 * np.cos(heading)] * 2, [R / 2 * np.sin(heading)] * 2,
                    [R / (2 * L), -R / (2 * L)], [1, 0], [0, 1]]
    Gbar[5:, 2:] = np.eye(3)
    zrows, qrows = law_kernels.sliding_mode_rows(Gbar, z, z_ref, z_ref_dot, e, Lam)
    np.testing.assert_allclose(zrows, [e_z, sigma, z_dyn, z_dyn_dot], rtol=0, atol=1e-15)
    v, u = Gbar @ z, Gbar @ z_dyn
    phi_dot = v[2]  # d/dt (R/2)(cos, sin) = phi' (R/2)(-sin, cos), on both wheel columns
    a = np.zeros(8)
    a[:2] = phi_dot * R / 2 * np.array([-np.sin(heading), np.cos(heading)]) * (
        z_dyn[0] + z_dyn[1])
    np.testing.assert_allclose(qrows, [v + u, 2 * a, v - u, -2 * a, v], rtol=0, atol=1e-14)
    # and after it: Eq. 34 from the two inverse-dynamics results
    Q = np.diag([3.0, 3.0, 2.0, 1.0, 0.5])
    id_plus, id_minus, D, damping = (rng.standard_normal(8) for _ in range(4))
    tau = law_kernels.sliding_mode_tau(Gbar, Q, zrows, qrows, id_plus, id_minus, D[:5], damping,
                                       Kd, K, 0.0)
    forces = Q @ z_dyn_dot + Gbar.T @ ((id_plus - id_minus) / 4 + damping * v) + D[:5]
    np.testing.assert_allclose(tau, forces - Kd @ sigma - K * np.sign(sigma), rtol=1e-13)


@pytest.mark.parametrize("make", [
    lambda: SplinePath([[0, 0, 0.5], [1, 0.5, 0.6], [2, 0, 0.7], [3, 1, 0.5], [4, 0, 0.5]]),
    lambda: ParametricCurve(lambda u: np.array([np.cos(u), np.sin(u), 0.1 * u**2]), (0.0, 3.0)),
], ids=["spline", "user_curve"])
def test_frame_at_one_s_equals_the_array_evaluation(make):
    """The compiled frame at one s equals the vectorized numpy/scipy evaluation of the
    same table (one RK4 step from the node to the left), at nodes, between them and at
    spline knots."""
    path = make()
    s = np.r_[np.linspace(0.0, path.length, 301), path._s_nodes[1:40:7]]
    if isinstance(path, SplinePath):
        s = np.r_[s, path.waypoint_arc_lengths()]
    s = np.clip(s, 0.0, path.length)
    batch = path.frame(s)
    for j, sj in enumerate(s):
        one = path.frame(float(sj))
        for name in ("r", "T", "N1", "N2"):
            np.testing.assert_allclose(getattr(one, name), getattr(batch, name)[j],
                                       rtol=0, atol=1e-12)
        for name in ("k1", "k2", "dk1", "dk2"):
            assert getattr(one, name) == pytest.approx(getattr(batch, name)[j], abs=1e-9)


_CACHE_PROBE = textwrap.dedent("""
    import json
    from pathfollow_drake import load_scenario, simulate
    from pathfollow_drake.common.kernel_cache import kernel_dispatchers
    from pathfollow_drake.paths import SplinePath
    simulate(load_scenario("paper"), duration=0.004)
    SplinePath([[0, 0, 0.5], [1, 0.5, 0.6], [2, 0, 0.7]]).frame(0.3)
    stats = {}
    for module, kernels in kernel_dispatchers().items():
        for name, kernel in kernels.items():
            st = kernel.stats
            stats[f"{module}.{name}"] = [sum(st.cache_hits.values()),
                                         sum(st.cache_misses.values())]
    print(json.dumps(stats))
""")


def test_a_second_process_loads_the_compiled_kernels_from_the_cache():
    """numba's own dispatcher statistics: after one process has run the loop, a second
    one finds every kernel it calls in the on-disk cache and compiles none."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT), str(ROOT / "tests"), os.environ.get("PYTHONPATH", "")]))
    runs = [subprocess.run([sys.executable, "-c", _CACHE_PROBE], env=env, cwd=ROOT,
                           capture_output=True, text=True, check=True) for _ in range(2)]
    stats = json.loads(runs[1].stdout.strip().splitlines()[-1])
    used = {name.rpartition(".")[2]: hits for name, (hits, _) in stats.items() if hits}
    assert {"kinematic_plan", "state_derivatives", "sliding_mode_rows", "sliding_mode_tau",
            "line_state", "spline_frame"} <= set(used)
    assert {name: misses for name, (_, misses) in stats.items() if misses} == {}


@pytest.mark.parametrize("make", [
    lambda: StraightLine([0.8, 0.1, 0.45], [1.0, 0.5, 0.0]),
    lambda: SplinePath([[0, 0, 0.5], [1, 0.5, 0.6], [2, 0, 0.7], [3, 1, 0.5]]),
    lambda: CircularArc([0.0, 0.0, 0.3], 0.5, sweep=np.pi),
], ids=["line", "spline", "arc"])
def test_source_vector_is_the_frame_and_eq_15(make):
    """The path source's one vector: the frame at s, then d1, s, d2, d3 with
    d = S^T (p - r) (Eq. 15) and the margin 1 - k1 d2 - k2 d3 (Eq. 20), from the frame's
    own fields in numpy."""
    path = make()
    rng = np.random.default_rng(3)
    for s in (0.0, 0.37, 0.9 * min(path.length, 3.0)):
        p = path.frame(s).r + 0.1 * rng.standard_normal(3)
        f = path.frame(s)
        v = path.source_vector(s, p)
        np.testing.assert_allclose(v[:16], path.frame_vector(s), rtol=0, atol=1e-15)
        d = np.array([f.T, f.N1, f.N2]) @ (p - f.r)
        np.testing.assert_allclose(v[16:21], [d[0], s, d[1], d[2], 1 - f.k1 * d[1] - f.k2 * d[2]],
                                   rtol=0, atol=1e-14)


_EDIT_PROBE = textwrap.dedent("""
    import json
    import numpy as np
    from pathfollow_drake.robot import kernels
    Jv, Gbar, z = np.eye(3, 8), np.eye(8, 5), np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    print(json.dumps(kernels.ee_velocity(Jv, Gbar, z).tolist()))
""")


def test_an_edit_of_a_called_kernel_file_is_not_hidden_by_the_cache(tmp_path):
    """numba keys a cached kernel by its own file, yet ``ee_velocity`` (robot/kernels.py)
    keeps the compiled ``_mv`` of common/numerics.py: after an edit of numerics.py the
    package's stamp drops the cached entries, so the second run computes with the new
    ``_mv`` (here: twice the product), where numba alone would load the old one."""
    import shutil

    copy = tmp_path / "pathfollow_drake"
    shutil.copytree(ROOT / "pathfollow_drake", copy,
                    ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    env.pop("NUMBA_CACHE_DIR", None)

    def run():
        return json.loads(subprocess.run([sys.executable, "-c", _EDIT_PROBE], env=env,
                                         cwd=tmp_path, capture_output=True, text=True,
                                         check=True).stdout.splitlines()[-1])

    assert run()[:3] == [1.0, 2.0, 3.0]
    numerics = copy / "common" / "numerics.py"
    numerics.write_text(numerics.read_text().replace(
        "        out[i] = v\n    return out\n", "        out[i] = 2.0 * v\n    return out\n", 1))
    assert run()[:3] == [4.0, 8.0, 12.0]  # both products doubled, none from the cache
