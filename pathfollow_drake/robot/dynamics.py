"""The reduced dynamics of a differential-drive mobile manipulator (Eq. 7).

The robot is read from a URDF/SDFormat file (:mod:`.loading`) into a
:class:`MultibodyPlant` that is used as a *model only* (never time-stepped).  From it
this module computes, in the package's coordinates (paper Sec. 2),

- generalized positions ``q = (x, y, phi, thetaR, thetaL, q_r)`` (``n_q = 5 + n_arm``),
- auxiliary velocities ``z = (omegaR, omegaL, q_r')`` (``n_z = 2 + n_arm``),
- the constraint matrix ``G(q_m)`` with ``q_m' = G(q_m) eta`` (Eq. 3) and
  ``Gbar = blkdiag(G, I)`` so that ``q' = Gbar z``,
- the end-effector position ``p(q)``, ``dp/dq`` and ``J* = dp/dq Gbar`` (Eq. 5, 26),
- the dynamics in the auxiliary velocities (Eq. 7)
  ``Q*(q) z' + C*(q, q') z + D*(q) = B* tau`` with ``Q* = Gbar^T M Gbar``,
  ``C* = Gbar^T (M Gbar' + C Gbar)`` (``C`` in Christoffel form) and
  ``D* = Gbar^T dV/dq``.

The same class also builds the *nominal* model of a controller (paper Sec. 7.2): body
parameters overridden and whole terms dropped.

Joint damping declared in the file acts as the generalized force ``-Gbar^T diag(d) q'``.

Coupled joints (URDF ``<mimic>``, ``RobotConfig.coupled_joints``) are one coordinate:
with the plant's velocities ``v_plant = S v`` (members ``= S`` leader ``+ offset``), the
model's mass matrix is ``S^T M S``, its Jacobians ``J S`` and its generalized forces
(gravity, inverse dynamics, damping) ``S^T tau``, so that ``Q* = Gbar^T S^T M S Gbar``.
Any robot works whose model has a base body (moved by a planar joint, or the file's root),
two driven wheel joints on the base on one axle parallel to its y axis and a serial arm of
revolute/prismatic joints; the names come from :class:`~.loading.RobotConfig`, and every
other joint is locked.
"""


import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import (
    JacobianWrtVariable,
    MultibodyForces,
    RevoluteJoint,
    RotationalInertia,
    SpatialInertia,
)

from ..common import numerics
from . import kernels
from .loading import RobotConfig, default_model_file, load_robot

__all__ = [
    "BodyOverride",
    "MobileManipulatorModel",
    "solve_spd",
]

_FLOAT64 = np.dtype(np.float64)


@dataclass
class BodyOverride:
    """A controller's estimate of one body's parameters (paper Sec. 7.2).

    Fields:
        body: name of the body in the model file.
        mass: new mass in kg; the unit inertia and centre of mass are kept, so the
            rotational inertia scales in proportion (as ``RigidBody.SetMass`` does).
        inertia_scale: the rotational inertia about the centre of mass is the model
            file's times this positive factor, whatever ``mass`` says (a scaled inertia
            stays physical).
        yaw_inertia: new moment of inertia about the body's z axis through its centre
            of mass, kg m^2 (the other central moments are kept).
        com: new centre of mass in the body frame, m (central inertia kept).
    """

    body: str = ""
    mass: float | None = None
    inertia_scale: float | None = None
    yaw_inertia: float | None = None
    com: list[float] | None = None


def solve_spd(A, b) -> np.ndarray:
    """Solve A x = b for a small symmetric positive-definite A (Cholesky, compiled kernel);
    ValueError if A is not positive definite."""
    x, ok = numerics.cholesky_solve(np.ascontiguousarray(A, dtype=float),
                                    np.ascontiguousarray(b, dtype=float))
    if not ok:
        raise ValueError("matrix is not positive definite (singular configuration)")
    return x


def _constraint_matrix(phi: float, R: float, L: float) -> np.ndarray:
    """G(q_m) of Eq. 3 for the platform with coordinates (x, y, phi, thetaR, thetaL)."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array(
        [
            [0.5 * R * c, 0.5 * R * c],
            [0.5 * R * s, 0.5 * R * s],
            [0.5 * R / L, -0.5 * R / L],
            [1.0, 0.0],
            [0.0, 1.0],
        ]
    )


class MobileManipulatorModel:
    """Kinematics and reduced dynamics (Eq. 7) of a differential-drive mobile manipulator.

    Parameters
    ----------
    model_file : str or Path, optional
        URDF or SDFormat file; ``None`` loads the package's robot (``models/``).
    config : RobotConfig, optional
        Names of the base body, wheel joints, arm joints and end-effector frame; the
        wheel radius and the positions of locked joints.
    strict : bool
        Refuse a file with any parser warning (``ValueError``); by default each warning
        is issued as a :class:`~.loading.ModelFileWarning` and the model loads.
    overrides : sequence of BodyOverride, optional
        Parameter estimates of a nominal model (the plant never uses these implicitly).
    drop_gravity : bool
        Nominal model without gravity: ``D* = 0``.
    drop_inertia_entries : sequence of (i, j)
        Entries of ``Q*`` set to zero (0-based; each also zeroes ``(j, i)``); an index may
        be a name from :attr:`z_names`.  The paper drops ``Q*44`` and ``Q*55``, i.e.
        ``[[3, 3], [4, 4]]``.
    drop_coriolis : bool
        Nominal model without ``C*``.
    drop_damping : bool
        Nominal model without the joint damping of the file.

    Notes
    -----
    All methods take and return numpy arrays in the package's coordinates (module
    docstring); the MultibodyPlant's own order is used only by :meth:`plant_positions`.
    """

    def __init__(
        self,
        model_file=None,
        *,
        config: RobotConfig | None = None,
        strict: bool = False,
        overrides=(),
        drop_gravity: bool = False,
        drop_inertia_entries=(),
        drop_coriolis: bool = False,
        drop_damping: bool = False,
        _warn: bool = True,
    ):
        self.model_file = Path(model_file) if model_file is not None else default_model_file()
        self.config = config if config is not None else RobotConfig()
        self.strict = bool(strict)
        self._loaded = load_robot(self.model_file, self.config, strict=self.strict, warn=_warn)
        self.plant = self._loaded.plant
        self._context = self.plant.CreateDefaultContext()
        self._read_structure()
        self._apply_overrides(list(overrides))
        self._drop_gravity = bool(drop_gravity)
        self._drop_coriolis = bool(drop_coriolis)
        self._drop_damping = bool(drop_damping)
        self._dropped = self._parse_dropped(drop_inertia_entries)
        self._dropped_array = np.array(self._dropped, dtype=np.int64).reshape(-1, 2)
        self._exact = self.is_exact
        # the damping over q' in the true dynamics and in this model's Eq. 34 part
        self._true_damping = self._damping if self._damping is not None else self._no_damping
        self._law_damping = self._no_damping if self.drop_damping else self._true_damping
        self._q_cache = None
        self._q_shape = (self.nq,)
        self._memo = {}
        self._kinematics = self._J_star = self._terms = None
        # where p, J and Gbar are computed and memoized: this model, or the model it was
        # derived from (with_options keeps the kinematics, so a plant and its controller
        # evaluating the same q share one computation)
        self._kin = self

    # ------------------------------------------------------------------ structure
    def _read_structure(self):
        loaded, cfg = self._loaded, self.config
        self.base_body = loaded.base_body
        self.base_joint = loaded.base_joint
        #: Wheel radius R (m): given, a wheel's collision radius, or the axle height.
        self.wheel_radius = loaded.wheel_radius
        #: Half track L: half the distance between the wheel centres.
        self.half_track = loaded.half_track
        self.ee_frame = loaded.ee_frame
        self.n_arm = len(cfg.arm_joints)
        self.nq = 5 + self.n_arm
        self.nz = 2 + self.n_arm
        self._arm_joints = loaded.arm_joints
        self._q_idx = loaded.q_index
        self._v_idx = loaded.v_index
        self._vv = np.ix_(self._v_idx, self._v_idx)
        # the package's order is usually the plant's own: then no reordering at all
        # coupled joints: the plant has more coordinates than the model, v_plant = S v
        self._S = loaded.coupling
        self._S_q, self._q_offset = loaded.coupling_q, loaded.coupling_offset
        coupled = self._S is not None
        self._q_same = not coupled and bool(np.all(self._q_idx == np.arange(self.nq)))
        self._v_same = not coupled and bool(np.all(self._v_idx == np.arange(self.nq)))
        self._no_forces = MultibodyForces(self.plant)
        self._world = self.plant.world_frame()
        self._origin = np.zeros(3)
        template = np.zeros((self.nq, self.nz))
        template[:5, :2] = _constraint_matrix(0.0, self.wheel_radius, self.half_track)
        template[5:, 2:] = np.eye(self.n_arm)
        self._Gbar_template = template  # Gbar(q) fills in the heading-dependent x, y rows
        #: Names of the generalized positions and auxiliary velocities.
        self.q_names = ["x", "y", "phi", "thetaR", "thetaL", *cfg.arm_joints]
        self.z_names = ["omegaR", "omegaL", *[f"{n}_dot" for n in cfg.arm_joints]]
        # viscous joint damping d over the velocities: -Gbar^T diag(d) q' in Eq. 7
        self._damping = loaded.damping if np.any(loaded.damping != 0) else None
        self._no_damping = np.zeros(self.nq)
        self._no_damping.setflags(write=False)
        self._no_gravity = np.zeros(self.nz)  # D* of a model without gravity
        self._no_gravity.setflags(write=False)

    # ------------------------------------------------------------------ read from the file
    @property
    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` over ``q`` from the file (``inf`` where none: x, y, phi,
        continuous joints)."""
        return self._loaded.position_lower.copy(), self._loaded.position_upper.copy()

    @property
    def velocity_limits(self) -> np.ndarray:
        """Largest ``|z_i|`` the file allows (wheel rates, arm joint rates; ``inf``: none)."""
        return self._loaded.velocity_limits.copy()

    @property
    def acceleration_limits(self) -> np.ndarray:
        """Largest deceleration towards a stop the file allows over ``z``
        (``drake:acceleration``, rad/s^2 or m/s^2; ``inf``: none)."""
        return self._loaded.acceleration_limits.copy()

    @property
    def effort_limits(self) -> np.ndarray:
        """Largest ``|tau_i|`` from the file: URDF ``<limit effort>``, or the actuator's
        effort limit (SDFormat, URDF transmissions); ``inf`` where none."""
        return self._loaded.effort_limits.copy()

    @property
    def locked_joints(self) -> dict[str, float]:
        """Joints that are neither wheels nor arm joints, welded at these positions."""
        return dict(self._loaded.locked_joints)

    @property
    def damping(self) -> np.ndarray:
        """Viscous damping of the file's joints over the velocities ``q'`` (package order)."""
        return self._loaded.damping.copy()

    @property
    def coupled_joints(self) -> dict[str, tuple[str, float, float]]:
        """Joints that move with an arm joint (the file's ``<mimic>`` and the config's
        ``coupled_joints``): follower -> (leader, multiplier, offset), ``q_follower =
        multiplier * q_leader + offset``; the leader's coordinate stands for the group."""
        return dict(self._loaded.followers)

    @property
    def parser_warnings(self) -> list[str]:
        """Drake's parser warnings for the file, one line each."""
        return list(self._loaded.warnings)

    def describe(self) -> str:
        """The structure read from the file: base, wheels, arm, locked joints and limits."""
        loaded, cfg = self._loaded, self.config
        base = (f"planar joint added, P at {np.round(self.P_in_base, 6).tolist()} in "
                f"'{cfg.base_body}'" if loaded.base_joint_added
                else f"planar joint '{loaded.base_joint.name()}' from the file")
        braking = bool(np.isfinite(self.acceleration_limits).any())  # drake:acceleration
        lines = [
            f"robot {self.model_file.name}: n_q = {self.nq}, n_z = {self.nz}",
            f"  base body '{cfg.base_body}': {base}",
            f"  wheels: right '{cfg.wheel_joints[0]}', left '{cfg.wheel_joints[1]}'; "
            f"R = {self.wheel_radius:.6g} m ({loaded.wheel_radius_source}), "
            f"L = {self.half_track:.6g} m",
            f"  arm: {', '.join(f'{j.name()} ({j.type_name()})' for j in loaded.arm_joints)}",
            f"  end effector: '{cfg.end_effector_frame}' on '{self.ee_frame.body().name()}'",
            "  locked: " + (", ".join(f"{n} = {v:g}" for n, v in loaded.locked_joints.items())
                            or "none"),
            *(["  coupled: " + ", ".join(f"{f} = {m:g} {lead} + {o:g}" for f, (lead, m, o)
                                          in loaded.followers.items())]
              if loaded.followers else []),
            f"  {'q':<22}{'lower':>10}{'upper':>10}   {'z':<26}{'velocity':>10}{'effort':>10}"
            + (f"{'accel':>10}" if braking else ""),
        ]
        lower, upper = self.position_limits
        for i in range(self.nq):
            row = f"  {self.q_names[i]:<22}{lower[i]:>10.4g}{upper[i]:>10.4g}"
            k = i - 3
            if 0 <= k < self.nz:
                row += (f"   {self.z_names[k]:<26}{self.velocity_limits[k]:>10.4g}"
                        f"{self.effort_limits[k]:>10.4g}"
                        + (f"{self.acceleration_limits[k]:>10.4g}" if braking else ""))
            lines.append(row)
        return "\n".join(lines)

    def __str__(self):
        return self.describe()

    @property
    def P_in_base(self) -> np.ndarray:
        """Position of frame P (the floor point under the axle midpoint) in the base
        body's frame."""
        frame = self._loaded.base_joint.frame_on_child()
        return frame.CalcPoseInBodyFrame(self._context).translation()

    def build_plant(self, scene_graph=None):
        """A new finalized MultibodyPlant of the same file and structure (same position
        order as :meth:`plant_positions`), e.g. registered with a SceneGraph to draw it."""
        return load_robot(self.model_file, self.config, strict=self.strict,
                          scene_graph=scene_graph, warn=False).plant

    def _apply_overrides(self, overrides):
        plant, context = self.plant, self._context
        for item in overrides:
            if isinstance(item, dict):
                item = BodyOverride(**item)
            if not plant.HasBodyNamed(item.body):
                raise ValueError(f"override names unknown body '{item.body}'")
            body = plant.GetBodyByName(item.body)
            M_BBo_B = body.CalcSpatialInertiaInBodyFrame(context)
            mass = M_BBo_B.get_mass()
            p_BoBcm = M_BBo_B.get_com()
            I_Bcm = M_BBo_B.Shift(p_BoBcm).CalcRotationalInertia().CopyToFullMatrix3()
            I_file = I_Bcm
            if item.mass is not None:
                if not (np.isfinite(item.mass) and item.mass > 0):
                    raise ValueError(f"override of '{item.body}': mass must be positive")
                if mass <= 0:
                    raise ValueError(f"override of '{item.body}': body is massless")
                I_Bcm = I_Bcm * (item.mass / mass)
                mass = float(item.mass)
            if item.inertia_scale is not None:
                if not (np.isfinite(item.inertia_scale) and item.inertia_scale > 0):
                    raise ValueError(f"override of '{item.body}': inertia_scale must be positive")
                I_Bcm = I_file * float(item.inertia_scale)
            if item.yaw_inertia is not None:
                if not (np.isfinite(item.yaw_inertia) and item.yaw_inertia >= 0):
                    raise ValueError(f"override of '{item.body}': yaw_inertia must be >= 0")
                I_Bcm = I_Bcm.copy()
                I_Bcm[2, 2] = item.yaw_inertia
            if item.com is not None:
                com = np.asarray(item.com, dtype=float)
                if com.shape != (3,) or not np.all(np.isfinite(com)):
                    raise ValueError(f"override of '{item.body}': com must be 3 finite numbers")
                p_BoBcm = com
            try:
                I = RotationalInertia(
                    I_Bcm[0, 0], I_Bcm[1, 1], I_Bcm[2, 2], I_Bcm[0, 1], I_Bcm[0, 2], I_Bcm[1, 2]
                )
                M_new = SpatialInertia.MakeFromCentralInertia(mass, p_BoBcm, I)
            except RuntimeError as err:
                raise ValueError(f"override of '{item.body}' is not physical: {err}") from None
            body.SetSpatialInertiaInBodyFrame(context, M_new)

    def _parse_dropped(self, entries):
        dropped = []
        for entry in entries:
            if len(entry) != 2:
                raise ValueError(f"drop_inertia_entries: {entry!r} is not a pair of indices")
            ij = []
            for k in entry:
                if isinstance(k, str):
                    if k not in self.z_names:
                        raise ValueError(f"drop_inertia_entries: unknown velocity name '{k}'")
                    k = self.z_names.index(k)
                if not (0 <= int(k) < self.nz):
                    raise ValueError(f"drop_inertia_entries: index {k} outside 0..{self.nz - 1}")
                ij.append(int(k))
            dropped.append(tuple(ij))
        return dropped

    @property
    def drop_gravity(self) -> bool:
        """True for a nominal model without gravity (``D* = 0``); fixed at construction."""
        return self._drop_gravity

    @property
    def drop_coriolis(self) -> bool:
        """True for a nominal model without ``C*``; fixed at construction."""
        return self._drop_coriolis

    @property
    def drop_damping(self) -> bool:
        """True for a nominal model without the file's joint damping; fixed at
        construction."""
        return self._drop_damping

    @property
    def is_exact(self) -> bool:
        """True when no term of the dynamics is dropped (parameters may be overridden)."""
        return not (self.drop_gravity or self.drop_coriolis or self._dropped
                    or (self.drop_damping and self._damping is not None))

    def with_options(self, **nominal_options) -> "MobileManipulatorModel":
        """A new model from the same file and config with the given nominal options."""
        model = MobileManipulatorModel(self.model_file, config=self.config, strict=self.strict,
                                       _warn=False, **nominal_options)
        model._kin = self._kin  # same file and joints: same kinematics (Sec. 7.2 errors are dynamic)
        return model

    # ------------------------------------------------------------------ context
    def _set_q(self, q):
        """q (package order) into the model's context if it changed, as a float64 array.

        Everything that depends on q alone is computed at most once per q: the kinematics
        bundle, the reduced inertia and gravity terms and the memoized full-tree terms
        are dropped here when q changes."""
        if type(q) is not np.ndarray or q.dtype is not _FLOAT64 or q.shape != self._q_shape:
            q = np.asarray(q, dtype=float)
            if q.shape != self._q_shape:
                raise ValueError(f"q must have {self.nq} entries, got shape {q.shape}")
        key = q.tobytes()
        if key != self._q_cache:
            self.plant.SetPositions(self._context, self._to_plant_q(q))
            self._q_cache = key
            self._memo = {}
            self._kinematics = self._J_star = self._terms = None
        return q

    def _memoized(self, q, name, compute):
        """Configuration-dependent terms, computed once per q."""
        self._set_q(q)
        return self._memo_value(name, compute)

    def _memo_value(self, name, compute):
        """The memoized term ``name`` at the context's q; ``compute()`` (which returns a
        read-only array) when this q has none yet."""
        value = self._memo.get(name)
        if value is None:
            value = self._memo[name] = compute()
        return value

    def _set_v(self, v):
        """Velocities (package order) into the model's context."""
        self.plant.SetVelocities(self._context, self._to_plant_v(v))

    def _to_plant_q(self, q):
        return q if self._q_same else self.plant_positions(q)

    def _to_plant_v(self, v):
        if self._v_same:
            return v
        if self._S is not None:  # the followers' rates from their leaders'
            return self._S @ v
        out = np.empty(self.nq)
        out[self._v_idx] = v
        return out

    def _from_plant_v(self, x):
        """A velocity-indexed vector (or the columns of a matrix) in the package's order:
        a generalized force (or a Jacobian) of the plant through the coupling, ``S^T f``
        (``J S``)."""
        if self._v_same:
            return x
        if self._S is not None:
            return x @ self._S
        return x[..., self._v_idx]

    def _check_z(self, z, name="z"):
        if type(z) is np.ndarray and z.dtype is _FLOAT64 and z.shape == (self.nz,):
            return z
        z = np.asarray(z, dtype=float)
        if z.shape != (self.nz,):
            raise ValueError(f"{name} must have {self.nz} entries, got shape {z.shape}")
        return z

    def plant_positions(self, q) -> np.ndarray:
        """q in the MultibodyPlant's own order (e.g. for visualization)."""
        q = np.asarray(q, dtype=float)
        if self._S_q is not None:  # followers at m q_leader + offset
            return self._S_q @ q + self._q_offset
        q_plant = np.empty(self.nq)
        q_plant[self._q_idx] = q
        return q_plant

    # ------------------------------------------------------------------ kinematics
    def G(self, q) -> np.ndarray:
        """G(q_m) (5 x 2) of Eq. 3."""
        return self.Gbar(q)[:5, :2].copy()

    def kinematics(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(p, Jw, Jv, Gbar)`` at ``q``, computed once per ``q`` and shared by the models
        derived with :meth:`with_options` (plant and controller): the end-effector
        position, its angular and translational velocity Jacobians (3 x n_q) and
        ``Gbar`` (read-only arrays)."""
        kin = self._kin
        q = kin._set_q(q)
        bundle = kin._kinematics
        if bundle is None:
            bundle = kin._kinematics = kin._compute_kinematics(q)
        return bundle

    def _gbar_at(self, q):
        """Gbar at q, with this model's context just set to q (:meth:`_set_q`)."""
        kin = self._kin
        if kin is self:
            bundle = self._kinematics
            if bundle is None:
                bundle = self._kinematics = self._compute_kinematics(q)
            return bundle[3]
        return self.kinematics(q)[3]

    def _compute_kinematics(self, q):
        Gb = self._Gbar_template.copy()  # constant entries set once
        phi = float(q[2])
        Gb[0, 0] = Gb[0, 1] = 0.5 * self.wheel_radius * math.cos(phi)
        Gb[1, 0] = Gb[1, 1] = 0.5 * self.wheel_radius * math.sin(phi)
        world = self._world
        Js = self.plant.CalcJacobianSpatialVelocity(
            self._context, JacobianWrtVariable.kV, self.ee_frame, self._origin, world, world)
        if not self._v_same:
            Js = self._from_plant_v(Js)
        bundle = (self.ee_frame.CalcPoseInWorld(self._context).translation(),
                  np.ascontiguousarray(Js[:3]), np.ascontiguousarray(Js[3:]), Gb)
        for array in bundle:
            array.setflags(write=False)
        return bundle

    def Gbar(self, q) -> np.ndarray:
        """blkdiag(G, I) so that q' = Gbar z."""
        return self.kinematics(q)[3]

    def _heading_rate(self, q, qdot) -> np.ndarray:
        """The one non-zero column of Gbar': d/dt (R/2)(cos phi, sin phi), the x and y rows
        of both wheel columns."""
        phi, rate = float(q[2]), 0.5 * self.wheel_radius * float(qdot[2])
        return np.array([-rate * math.sin(phi), rate * math.cos(phi)])

    def Gbar_dot(self, q, qdot) -> np.ndarray:
        """Time derivative of Gbar along a motion with velocity qdot (only phi enters)."""
        out = np.zeros((self.nq, self.nz))
        out[:2, 0] = out[:2, 1] = self._heading_rate(q, qdot)
        return out

    def _Gbar_dot_times(self, q, qdot, w) -> np.ndarray:
        """Gbar'(q, qdot) w without forming Gbar'."""
        return kernels.heading_rate_times(self.Gbar(q), qdot, w)

    def ee_position(self, q) -> np.ndarray:
        """p(q): position of the end-effector point E in the world."""
        return self.kinematics(q)[0]

    def _spatial_jacobian(self, q):
        """(Jw, Jv): angular and translational velocity Jacobians of E (3 x n_q each)."""
        return self.kinematics(q)[1:3]

    def ee_jacobian(self, q) -> np.ndarray:
        """dp/dq (3 x n_q); q' = v for every joint of the model."""
        return self._spatial_jacobian(q)[1]

    def _check_chain_form(self):
        revolute = [f for f in self._loaded.followers
                    if isinstance(self.plant.GetJointByName(f), RevoluteJoint)]
        if revolute:
            raise ValueError(f"the Jacobian's rate of coupled revolute joints "
                             f"({', '.join(revolute)}) is not computed")

    def ee_jacobian_dot(self, q, qdot) -> np.ndarray:
        """d/dt (dp/dq) along a motion with velocity qdot (3 x n_q), exactly.

        From the spatial Jacobian alone, walking the chain base -> tip (x, y, phi, wheels,
        arm): column j is ``Jv_j = a_j x (p - o_j)`` (revolute) or ``a_j`` (prismatic), and
        ``d/dt Jv_j = w_j x Jv_j + Jw_j x sum_{k >= j} Jv_k qdot_k`` with ``w_j`` the angular
        velocity of joint j's parent, ``sum_{k < j} Jw_k qdot_k`` (the Jacobi identity
        merges the rates of ``a_j`` and of ``p - o_j``).  Wheel columns are zero.  A group
        of coupled prismatic joints is one column of this form (its members translate
        along axes fixed in its parent); a coupled revolute group is refused.
        """
        self._check_chain_form()
        _, Jw, Jv, _ = self.kinematics(q)
        return kernels.ee_jacobian_dot(Jw, Jv, np.asarray(qdot, dtype=float))

    def J_star_dot(self, q, qdot) -> np.ndarray:
        """d/dt J* = d/dt(dp/dq) Gbar + dp/dq Gbar' along the velocity qdot."""
        self._check_chain_form()
        _, Jw, Jv, Gb = self.kinematics(q)
        return kernels.j_star_dot(Jw, Jv, Gb, np.asarray(qdot, dtype=float))

    def J_star(self, q) -> np.ndarray:
        """J* = dp/dq Gbar (3 x n_z), so that p' = J* z (Eq. 26); read-only, once per q."""
        kin = self._kin
        _, _, Jv, Gb = self.kinematics(q)
        Js = kin._J_star
        if Js is None:
            Js = kin._J_star = Jv @ Gb
            Js.setflags(write=False)
        return Js

    def body_pose(self, q, name: str) -> RigidTransform:
        """Pose X_WB of the named body at ``q`` (locked bodies at their locked positions;
        P on the floor, z = 0)."""
        if not self.plant.HasBodyNamed(name):
            raise ValueError(f"unknown body '{name}'")
        self._set_q(q)
        return self.plant.EvalBodyPoseInWorld(self._context, self.plant.GetBodyByName(name))

    def ee_rotation(self, q) -> np.ndarray:
        """R_WE(q): the end-effector frame's rotation in the world (3 x 3, read-only),
        once per q."""
        return self._memoized(q, "R_E", self._compute_ee_rotation)

    def _compute_ee_rotation(self):
        R = np.array(self.ee_frame.CalcPoseInWorld(self._context).rotation().matrix())
        R.setflags(write=False)
        return R

    def ee_pose(self, q) -> RigidTransform:
        """Pose X_WE of the end-effector frame."""
        self._set_q(q)
        return self.ee_frame.CalcPoseInWorld(self._context)

    # ------------------------------------------------------------------ full-tree dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """M(q) of the unconstrained tree (n_q x n_q)."""
        return self._memoized(q, "M", self._compute_mass_matrix)

    def _compute_mass_matrix(self):
        M = self.plant.CalcMassMatrix(self._context)
        if self._S is not None:  # the mass matrix of the coupled coordinates, S^T M S
            M = np.ascontiguousarray(self._S.T @ M @ self._S)
        elif not self._v_same:
            M = M[self._vv]
        M.setflags(write=False)
        return M

    def bias(self, q, v) -> np.ndarray:
        """C(q, v) v of the unconstrained tree (Drake's bias term)."""
        self._set_q(q)
        self._set_v(np.asarray(v, dtype=float))
        return self._from_plant_v(self.plant.CalcBiasTerm(self._context))

    def _inverse_dynamics(self, v, vdot) -> np.ndarray:
        """M vdot + C(q, v) v at the context's q, without gravity or other applied forces."""
        if self._v_same:
            self.plant.SetVelocities(self._context, v)
            return self.plant.CalcInverseDynamics(self._context, vdot, self._no_forces)
        self.plant.SetVelocities(self._context, self._to_plant_v(v))
        return self._from_plant_v(self.plant.CalcInverseDynamics(
            self._context, self._to_plant_v(vdot), self._no_forces))

    def _polarized(self, v, u, a) -> np.ndarray:
        """``M a + C(q, v) u`` at the context's q, C in Christoffel form, from two
        inverse-dynamics calls: ``1/4 (ID(v + u, 2 a) - ID(v - u, -2 a))`` (polarization of
        the bias term, which is symmetric in its two velocities)."""
        return 0.25 * (self._inverse_dynamics(v + u, 2.0 * a)
                       - self._inverse_dynamics(v - u, -2.0 * a))

    def coriolis_product(self, q, v, w) -> np.ndarray:
        """C(q, v) w in Christoffel form, by polarization of the bias term:
        C(q, v) w = 1/4 (b(q, v + w) - b(q, v - w))."""
        self._set_q(q)
        return self._polarized(np.asarray(v, dtype=float), np.asarray(w, dtype=float),
                               np.zeros(self.nq))

    def coriolis_matrix(self, q, v) -> np.ndarray:
        """C(q, v) (n_q x n_q), C_ij = sum_k Gamma_ijk v_k."""
        eye = np.eye(self.nq)
        return np.column_stack([self.coriolis_product(q, v, eye[:, j]) for j in range(self.nq)])

    def gravity_forces(self, q) -> np.ndarray:
        """tau_g(q) = -dV/dq (Drake's CalcGravityGeneralizedForces, right-hand side)."""
        return self._memoized(q, "tau_g", self._compute_gravity)

    def _compute_gravity(self):
        tau_g = self._from_plant_v(self.plant.CalcGravityGeneralizedForces(self._context))
        tau_g.setflags(write=False)
        return tau_g

    def potential_energy(self, q) -> float:
        """V(q), gravitational potential energy (zero at z = 0)."""
        self._set_q(q)
        return float(self.plant.CalcPotentialEnergy(self._context))

    def kinetic_energy(self, q, z) -> float:
        """1/2 z^T Q* z of the true (undropped) inertia."""
        v = self.Gbar(q) @ self._check_z(z)
        return 0.5 * float(v @ self.mass_matrix(q) @ v)

    # ------------------------------------------------------------------ reduced dynamics (Eq. 7)
    def Q_star(self, q) -> np.ndarray:
        """Q*(q) = Gbar^T M Gbar (Eq. 7), with the dropped entries zeroed."""
        return self._dynamics(q)[0]

    def _dynamics(self, q):
        """``(Q*, tau_g, D*)`` at q, once per q: Eq. 7's configuration terms as this model
        has them (dropped entries zeroed; without gravity ``D* = 0`` and ``tau_g`` None,
        not computed)."""
        q = self._set_q(q)
        terms = self._terms
        if terms is None:
            terms = self._terms = self._compute_dynamics(q, self._gbar_at(q))
        return terms

    def _compute_dynamics(self, q, Gb):
        """``(Q*, tau_g, D*)`` with the context at ``q`` (after :meth:`_set_q`)."""
        M = self._memo_value("M", self._compute_mass_matrix)
        if self._drop_gravity:
            Q = kernels.reduced_inertia(Gb, M, self._dropped_array)
            Q.setflags(write=False)
            return Q, None, self._no_gravity
        tau_g = self._memo_value("tau_g", self._compute_gravity)
        Q, D = kernels.reduced_terms(Gb, M, self._dropped_array, tau_g)
        Q.setflags(write=False)
        D.setflags(write=False)
        return Q, tau_g, D

    def C_star(self, q, qdot) -> np.ndarray:
        """C*(q, q') = Gbar^T (M Gbar' + C Gbar) (Eq. 7); zero if Coriolis is dropped."""
        if self.drop_coriolis:
            return np.zeros((self.nz, self.nz))
        qdot = np.asarray(qdot, dtype=float)
        Gb = self.Gbar(q)
        M = self.mass_matrix(q)
        return Gb.T @ (M @ self.Gbar_dot(q, qdot) + self.coriolis_matrix(q, qdot) @ Gb)

    def C_star_times(self, q, qdot, w) -> np.ndarray:
        """C*(q, q') w without forming C*: Gbar^T (M Gbar' w + C(q, q') Gbar w), with two
        inverse-dynamics calls (``_polarized``)."""
        if self.drop_coriolis:
            return np.zeros(self.nz)
        q = self._set_q(q)
        qdot = np.asarray(qdot, dtype=float)
        w = self._check_z(w, "w")
        Gb = self.Gbar(q)
        return Gb.T @ self._polarized(qdot, Gb @ w, self._Gbar_dot_times(q, qdot, w))

    def D_star(self, q) -> np.ndarray:
        """D*(q) = Gbar^T dV/dq = -Gbar^T tau_g (Eq. 7); zero if gravity is dropped."""
        return self._dynamics(q)[2]

    def B_star(self, q=None) -> np.ndarray:
        """B* = I: the wheel motors act between platform and wheel, so G^T B_m = I."""
        return np.eye(self.nz)

    def energy(self, q, z) -> float:
        """Kinetic + potential energy of the true model."""
        return self.kinetic_energy(q, z) + self.potential_energy(q)

    def damping_forces(self, q, z) -> np.ndarray:
        """``Gbar^T diag(d) q'`` at ``q' = Gbar z``: the file's joint damping on the left of
        Eq. 7 (zero for a file without damping)."""
        if self._damping is None:
            return np.zeros(self.nz)
        Gb = self.Gbar(q)
        return Gb.T @ (self._damping * (Gb @ self._check_z(z)))

    def reference_terms(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(Gbar, Q*, D*, d)`` at ``q`` as this model has them: the configuration terms of
        Eq. 34's model part (dropped entries zeroed, ``D* = 0`` without gravity) and the
        viscous damping ``d`` over ``q'`` that enters it (zeros without damping or with
        ``drop_damping``); read-only, once per ``q``."""
        q = self._set_q(q)
        Gb = self._gbar_at(q)
        terms = self._terms
        if terms is None:
            terms = self._terms = self._compute_dynamics(q, Gb)
        return Gb, terms[0], terms[2], self._law_damping

    def polarized_inverse_dynamics(self, q, rows) -> tuple[np.ndarray, np.ndarray]:
        """``(ID(v + u, 2a), ID(v - u, -2a))`` at ``q`` from the first four rows of
        ``rows`` (``v + u``, ``2a``, ``v - u``, ``-2a``), so that their difference over 4 is
        ``M a + C(q, v) u`` (Christoffel form, see :meth:`coriolis_product`); zeros
        without Coriolis (``drop_coriolis``)."""
        if self._drop_coriolis:
            return self._no_damping, self._no_damping
        self._set_q(q)
        return (self._inverse_dynamics(rows[0], rows[1]),
                self._inverse_dynamics(rows[2], rows[3]))

    def reference_forces(self, q, z, w, w_dot) -> np.ndarray:
        """``Q*(q) w' + C*(q, q') w + D*(q)`` at ``q' = Gbar z``: the model part of Eq. 34,
        plus the joint damping ``Gbar^T diag(d) q'`` of the file.

        Each term as this model has it (dropped entries and terms left out); ``C* w`` as in
        :meth:`C_star_times`.
        """
        Gb, Q, D, damping = self.reference_terms(q)
        # rows v + u, 2 Gbar' w, v - u, v with v = Gbar z, u = Gbar w
        args = kernels.polarization(Gb, self._check_z(z), self._check_z(w, "w"))
        id_plus, id_minus = self.polarized_inverse_dynamics(
            q, (args[0], args[1], args[2], -args[1]))
        return kernels.reference_forces(Gb, Q, self._check_z(w_dot, "w_dot"), id_plus,
                                        id_minus, D, damping, args[3])

    def forward_dynamics(self, q, z, tau) -> np.ndarray:
        """z' from Eq. 7 with generalized forces tau (in the z coordinates).

        ``Q* z' = tau - Gbar^T (M Gbar' z + C(q, v) v - tau_g + diag(d) v)``, ``v = Gbar z``,
        with one inverse-dynamics call for the bracket (``d``: the file's joint damping).
        Uses the full, undropped terms; intended for the plant (true model).
        """
        return self.state_derivatives(q, z, tau)[self.nq:]

    def state_derivatives(self, q, z, tau) -> np.ndarray:
        """``(q', z')`` in one vector: ``q' = Gbar z`` (Eq. 3) and ``z'`` as
        :meth:`forward_dynamics` computes it (true model)."""
        return self._state_derivatives(q, self._check_z(z), self._check_z(tau, "tau"))

    def _state_derivatives(self, q, z, tau) -> np.ndarray:
        """:meth:`state_derivatives` for ``z`` and ``tau`` already float64 arrays of
        ``n_z`` entries (a plant's ports); ``q`` is checked as always."""
        q = self._set_q(q)
        Gb = self._gbar_at(q)
        if self._exact:
            terms = self._terms
            if terms is None:
                terms = self._terms = self._compute_dynamics(q, Gb)
            Q, tau_g = terms[0], terms[1]
        else:
            Q, tau_g = Gb.T @ self.mass_matrix(q) @ Gb, self.gravity_forces(q)
        rates = kernels.drive_rates(Gb, z)  # rows v = Gbar z and Gbar' z
        xdot, ok = kernels.state_derivatives(
            Gb, Q, tau, self._inverse_dynamics(rates[0], rates[1]), tau_g, self._true_damping,
            rates[0])
        if not ok:
            raise ValueError("matrix is not positive definite (singular configuration)")
        return xdot

    def body_mass(self, name: str) -> float:
        """Mass of a named body in this model (overrides included)."""
        if not self.plant.HasBodyNamed(name):
            raise ValueError(f"unknown body '{name}'")
        return float(self.plant.GetBodyByName(name).get_mass(self._context))

    def body_spatial_inertia(self, name: str) -> SpatialInertia:
        """Spatial inertia about the body origin, in the body frame (overrides included)."""
        if not self.plant.HasBodyNamed(name):
            raise ValueError(f"unknown body '{name}'")
        return self.plant.GetBodyByName(name).CalcSpatialInertiaInBodyFrame(self._context)
