"""Independent derivations (sympy) of the test robots' dynamics.

Nothing here uses Drake: each robot is written out as rigid bodies (mass, centre of mass
and orientation as functions of q, central inertia in the body frame), the Lagrangian
T - V is formed, and M(q), its Christoffel symbols and dV/dq are differentiated from it.
The numbers are typed from the paper's Table 1 (the reference the model file must match).
"""

from __future__ import annotations

import numpy as np
import sympy as sp

G_ACC = 9.81

#: The paper's Table 1 (and the inertias it implies), typed here as the independent reference.
ROBOT = dict(Mp=94.0, Iz=6.609, Irp=3.4, Mk=5.0, R=0.075, L=0.3, l=0.2, h=0.15,
            l2=0.3, m2=20.0, l3=0.2, m3=20.0)


def rot_x(a):
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


class Lagrangian:
    """M(q), dM/dq, dV/dq and p(q) of a tree of rigid bodies, from T - V."""

    def __init__(self, q, bodies, ee, params=()):
        n = len(q)
        qd = sp.symbols(f"qd0:{n}")
        T = 0
        V = 0
        for m, p_W, R_WB, I_B in bodies:
            v = p_W.jacobian(q) * sp.Matrix(qd)
            Rdot = sum((R_WB.diff(qk) * qdk for qk, qdk in zip(q, qd)), sp.zeros(3, 3))
            W = R_WB.T * Rdot  # body-frame angular velocity, as a skew matrix
            w = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])
            T += sp.Rational(1, 2) * m * (v.T * v)[0] + sp.Rational(1, 2) * (w.T * I_B * w)[0]
            V += m * G_ACC * p_W[2]
        M = sp.Matrix(n, n, lambda i, j: sp.diff(T, qd[i], qd[j]))
        args = (list(q), list(params))
        self._M = sp.lambdify(args, M, cse=True)
        self._dM = sp.lambdify(args, [M.diff(qk) for qk in q], cse=True)
        self._dV = sp.lambdify(args, [V.diff(qk) for qk in q], cse=True)
        self._V = sp.lambdify(args, V, cse=True)
        self._p = sp.lambdify(args, ee, cse=True)
        self.n = n

    def M(self, q, params=()):
        return np.array(self._M(list(q), list(params)), dtype=float)

    def dM(self, q, params=()):
        """dM[k] = dM/dq_k."""
        return np.array(self._dM(list(q), list(params)), dtype=float)

    def dV(self, q, params=()):
        return np.array(self._dV(list(q), list(params)), dtype=float).ravel()

    def V(self, q, params=()):
        return float(self._V(list(q), list(params)))

    def ee(self, q, params=()):
        return np.array(self._p(list(q), list(params)), dtype=float).ravel()

    def coriolis(self, q, v, params=()):
        """C_ij = sum_k Gamma_ijk v_k, Gamma_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)."""
        dM = self.dM(q, params)  # dM[k, i, j]
        gamma = 0.5 * (np.einsum("kij->ijk", dM) + np.einsum("jik->ijk", dM)
                       - np.einsum("ijk->ijk", dM))
        return np.einsum("ijk,k->ij", gamma, v)


def gbar(phi, R, L, n_arm):
    """Constraint matrix (Eq. 3) written out by hand."""
    Gb = np.zeros((5 + n_arm, 2 + n_arm))
    Gb[0, :2] = R / 2 * np.cos(phi)
    Gb[1, :2] = R / 2 * np.sin(phi)
    Gb[2, :2] = [R / (2 * L), -R / (2 * L)]
    Gb[3, 0] = 1.0
    Gb[4, 1] = 1.0
    Gb[5:, 2:] = np.eye(n_arm)
    return Gb


def gbar_dot(phi, phidot, R, n_arm):
    Gd = np.zeros((5 + n_arm, 2 + n_arm))
    Gd[0, :2] = -R / 2 * np.sin(phi) * phidot
    Gd[1, :2] = R / 2 * np.cos(phi) * phidot
    return Gd


def reduced(lag, q, z, R, L, params=()):
    """Q*, C*, D* of Eq. 7 from the derivation."""
    n_arm = lag.n - 5
    Gb = gbar(q[2], R, L, n_arm)
    qdot = Gb @ z
    Gd = gbar_dot(q[2], qdot[2], R, n_arm)
    M = lag.M(q, params)
    Q = Gb.T @ M @ Gb
    C = Gb.T @ (M @ Gd + lag.coriolis(q, qdot, params) @ Gb)
    D = Gb.T @ lag.dV(q, params)
    return Q, C, D


def paper_robot():
    """The paper's robot; parameters (Iz, m3) left symbolic for override tests."""
    x, y, phi, thR, thL, q1, q2, q3 = q = sp.symbols("x y phi thR thL q1 q2 q3")
    Iz, m3 = sp.symbols("Iz m3")
    S = {k: sp.nsimplify(v) for k, v in ROBOT.items()}
    Mp, Irp, Mk, R, L, l, h, l2, m2, l3 = (S[k] for k in
                                          ("Mp", "Irp", "Mk", "R", "L", "l", "h", "l2", "m2", "l3"))
    o = sp.Matrix([x, y, 0])
    Rp = rot_z(phi)
    wheel_I = sp.diag(Mk * R**2 / 4, Mk * R**2 / 2, Mk * R**2 / 4)
    base = o + Rp * sp.Matrix([l, 0, h + q2])
    R2 = rot_z(phi + q1)
    R3 = R2 * rot_y(-q3)
    bodies = [
        (Mp, o + Rp * sp.Matrix([0, 0, R]), Rp, sp.diag(Irp, Irp, Iz)),
        (Mk, o + Rp * sp.Matrix([0, -L, R]), Rp * rot_y(thR), wheel_I),
        (Mk, o + Rp * sp.Matrix([0, L, R]), Rp * rot_y(thL), wheel_I),
        (m2, base + R2 * sp.Matrix([l2 / 2, 0, 0]), R2, sp.diag(0, m2 * l2**2 / 12, m2 * l2**2 / 12)),
        (m3, base + R2 * sp.Matrix([l2, 0, 0]) + R3 * sp.Matrix([l3 / 2, 0, 0]), R3,
         sp.diag(0, m3 * l3**2 / 12, m3 * l3**2 / 12)),
    ]
    ee = base + R2 * sp.Matrix([l2, 0, 0]) + R3 * sp.Matrix([l3, 0, 0])
    return Lagrangian(q, bodies, ee, params=(Iz, m3))


def four_joint_robot():
    """The robot of tests/data/mm_four_joint_arm.urdf, written out by hand."""
    q = sp.symbols("x y phi thR thL q1 q2 q3 q4")
    x, y, phi, thR, thL, q1, q2, q3, q4 = q
    r = sp.Rational
    o = sp.Matrix([x, y, 0])
    Rp = rot_z(phi)
    wheel_I = sp.diag(r(75, 10000), r(15, 1000), r(75, 10000))
    R1 = Rp * rot_z(q1)
    o1 = o + Rp * sp.Matrix([r(15, 100), 0, r(3, 10)])
    R2 = R1 * rot_y(-q2)
    o2 = o1 + R1 * sp.Matrix([0, 0, r(1, 10)])
    R3 = R2 * rot_y(-q3)
    o3 = o2 + R2 * sp.Matrix([r(4, 10), 0, 0])
    R4 = R3 * rot_x(q4)
    o4 = o3 + R3 * sp.Matrix([r(3, 10), 0, 0])
    bodies = [
        (60, o + Rp * sp.Matrix([r(2, 100), r(1, 100), r(1, 10)]), Rp, sp.diag(2, r(5, 2), 4)),
        (3, o + Rp * sp.Matrix([0, -r(1, 4), r(1, 10)]), Rp * rot_y(thR), wheel_I),
        (3, o + Rp * sp.Matrix([0, r(1, 4), r(1, 10)]), Rp * rot_y(thL), wheel_I),
        (4, o1 + R1 * sp.Matrix([0, 0, r(5, 100)]), R1, sp.diag(r(2, 100), r(2, 100), r(1, 100))),
        (6, o2 + R2 * sp.Matrix([r(2, 10), 0, 0]), R2, sp.diag(r(4, 1000), r(8, 100), r(8, 100))),
        (3, o3 + R3 * sp.Matrix([r(15, 100), 0, 0]), R3,
         sp.diag(r(2, 1000), r(225, 10000), r(225, 10000))),
        (1, o4 + R4 * sp.Matrix([r(3, 100), r(1, 100), 0]), R4,
         sp.diag(r(3, 1000), r(2, 1000), r(2, 1000))),
    ]
    ee = o4 + R4 * sp.Matrix([r(8, 100), 0, r(5, 100)])
    return Lagrangian(q, bodies, ee)
