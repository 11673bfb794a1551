"""Free flight as one rigid body: the vehicle stepped without its arm joints while nothing is near.

While every arm rests on its outer stop, held there by the preload, and the world's clearance
check proves that nothing can touch the vehicle for a while, the arms are rigidly part of the
body: the vehicle *is* one rigid body with the mass, centre of mass and inertia of the whole
robot at full arm length. Stepping it as such costs PyBullet about a quarter of the articulated
body held by its joint motors (measured 2026-12-13: 2.9-3.6 µs against 11.8-12.9 µs a step).
:class:`FreeFlightBody` is that rigid body, in a second PyBullet client of its own (nothing else
in it: no floor, no obstacles, no collision shape), with the world's time step and gravity. The
world hands the vehicle over when it is free and takes it back before anything can touch it; the
articulated body in the main client is not stepped meanwhile (its obstacles are fixed: a world
with a moving obstacle never hands over). The world uses it only when the preload holds each arm
on its stop under the largest push along the arm that free flight can make (the sliding mass at
every rotor's cap plus gravity); the centripetal load of a yaw rate pushes the arm onto its
outer stop, which holds any load.

Frames. PyBullet reports a base by its inertial frame. The articulated body's base inertial frame
("BIF": the centre body's centre of mass) is the frame every state of the world is given in; the
rigid body's frame ("PF") sits at the whole vehicle's centre of mass ``c`` (BIF coordinates) along
the principal axes ``V`` (columns, BIF coordinates) of the whole vehicle's inertia about ``c``::

    R_PF = R_BIF V,   p_PF = p_BIF + R_BIF c,   v_PF = v_BIF + w x (R_BIF c)

and back. The rotor wrench, computed about the BIF origin in BIF coordinates, is moved to ``c``
(``M_c = M - c x F``) and turned into PF coordinates.
"""

from __future__ import annotations

import numpy as np

from ..onboard._linalg import mat_to_quat  # (plain arithmetic, no flight software)
from .client import connect, pb

_LINK_FRAME = pb.LINK_FRAME  # (a module attribute read per step, bound once)


def _rotate(q, c):
    """The vector c turned by the unit quaternion q = (x, y, z, w): c + 2w (u x c) + 2 u x (u x c)."""
    x, y, z, w = q
    cx, cy, cz = c
    tx, ty, tz = 2.0 * (y * cz - z * cy), 2.0 * (z * cx - x * cz), 2.0 * (x * cy - y * cx)
    return (cx + w * tx + (y * tz - z * ty), cy + w * ty + (z * tx - x * tz), cz + w * tz + (x * ty - y * tx))


def _qmul(a, b):
    """Hamilton product of (x, y, z, w) quaternions."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


class FreeFlightBody:
    """The whole vehicle as one rigid body in a client of its own.

    Parameters
    ----------
    client, body
        The main client and the articulated vehicle, arms at full length (read once).
    dt, gravity
        The world's time step and gravity (m/s²).
    """

    def __init__(self, client: int, body: int, dt: float, gravity: float):
        mass, com, inertia = _vehicle_inertia(client, body)
        self.mass_kg = mass
        w, v = np.linalg.eigh(inertia)
        if np.linalg.det(v) < 0.0:
            v[:, 2] = -v[:, 2]
        self._c = tuple(float(x) for x in com)  # whole-vehicle CoM, BIF coordinates
        w_, x_, y_, z_ = mat_to_quat(tuple(float(e) for e in v.ravel()))  # (w, x, y, z), w >= 0
        self._q_v = (x_, y_, z_, w_)  # PF relative to BIF, as PyBullet orders it
        self._q_v_inv = (-self._q_v[0], -self._q_v[1], -self._q_v[2], self._q_v[3])
        self._last_orn = (0.0, 0.0, 0.0, 1.0)
        self._vt = tuple(tuple(float(x) for x in row) for row in v.T)  # BIF -> PF coordinates
        self._ctx = connect(False, reuse=True)
        self.client = c = self._ctx.__enter__()
        pb.setPhysicsEngineParameter(fixedTimeStep=dt, deterministicOverlappingPairs=1, physicsClientId=c)
        pb.setGravity(0, 0, -gravity, physicsClientId=c)
        self.body = pb.createMultiBody(baseMass=mass, baseCollisionShapeIndex=-1, baseVisualShapeIndex=-1,
                                       basePosition=(0.0, 0.0, 0.0), physicsClientId=c)
        pb.changeDynamics(self.body, -1, localInertiaDiagonal=[float(x) for x in w], linearDamping=0.0,
                          angularDamping=0.0, physicsClientId=c)
        self.principal_inertia = tuple(float(x) for x in w)

    # -- hand-over ---------------------------------------------------------------------------
    def take(self, pos, orn, vel, omega) -> None:
        """Start from the articulated body's base state (BIF pose and velocity, world frame)."""
        rc = _rotate(orn, self._c)
        p = (pos[0] + rc[0], pos[1] + rc[1], pos[2] + rc[2])
        wx, wy, wz = omega
        v = (vel[0] + wy * rc[2] - wz * rc[1], vel[1] + wz * rc[0] - wx * rc[2], vel[2] + wx * rc[1] - wy * rc[0])
        c, b = self.client, self.body
        pb.resetBasePositionAndOrientation(b, p, _qmul(orn, self._q_v), physicsClientId=c)
        pb.resetBaseVelocity(b, v, omega, physicsClientId=c)
        self._last_orn = tuple(orn)

    def base_state(self):
        """The articulated body's base state (BIF pose, velocity, angular velocity) now."""
        c, b = self.client, self.body
        p, q = pb.getBasePositionAndOrientation(b, c)
        v, omega = pb.getBaseVelocity(b, c)
        # (_qmul(q, q_v^-1) and _rotate(orn, c) written out: this runs at the inner-loop rate.)
        ax, ay, az, aw = q
        bx, by, bz, bw = self._q_v_inv
        x, y, z, w = (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                      aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)
        # q and -q are one attitude; PyBullet may hand either back. Report the one continuous
        # with the articulated body's at the hand-over and with the last reading since.
        lx, ly, lz, lw = self._last_orn
        if x * lx + y * ly + z * lz + w * lw < 0.0:
            x, y, z, w = -x, -y, -z, -w
        self._last_orn = orn = (x, y, z, w)
        cx, cy, cz = self._c
        tx, ty, tz = 2.0 * (y * cz - z * cy), 2.0 * (z * cx - x * cz), 2.0 * (x * cy - y * cx)
        rx, ry, rz = cx + w * tx + (y * tz - z * ty), cy + w * ty + (z * tx - x * tz), cz + w * tz + (x * ty - y * tx)
        wx, wy, wz = omega
        return ((p[0] - rx, p[1] - ry, p[2] - rz), orn,
                (v[0] - (wy * rz - wz * ry), v[1] - (wz * rx - wx * rz), v[2] - (wx * ry - wy * rx)), omega)

    # -- stepping ----------------------------------------------------------------------------
    def apply(self, force, moment) -> None:
        """A wrench given about the BIF origin in BIF coordinates, for the next step."""
        fx, fy, fz = force
        cx, cy, cz = self._c
        mx = moment[0] - (cy * fz - cz * fy)
        my = moment[1] - (cz * fx - cx * fz)
        mz = moment[2] - (cx * fy - cy * fx)
        a, b_, c_ = self._vt
        c, b = self.client, self.body
        pb.applyExternalForce(b, -1, (a[0] * fx + a[1] * fy + a[2] * fz, b_[0] * fx + b_[1] * fy + b_[2] * fz,
                                      c_[0] * fx + c_[1] * fy + c_[2] * fz), (0.0, 0.0, 0.0), _LINK_FRAME, c)
        pb.applyExternalTorque(b, -1, (a[0] * mx + a[1] * my + a[2] * mz, b_[0] * mx + b_[1] * my + b_[2] * mz,
                                       c_[0] * mx + c_[1] * my + c_[2] * mz), _LINK_FRAME, c)

    def step_thrust(self, thrust: float, mx: float, my: float, mz: float) -> None:
        """:meth:`apply` for a force along the BIF z axis (the rotors' thrust when the base's
        inertial frame is the body frame), then :meth:`step`: fewer products, the same wrench."""
        cx, cy, _ = self._c
        mx -= cy * thrust
        my += cx * thrust
        a, b_, c_ = self._vt
        c, b = self.client, self.body
        pb.applyExternalForce(b, -1, (a[2] * thrust, b_[2] * thrust, c_[2] * thrust), (0.0, 0.0, 0.0),
                              _LINK_FRAME, c)
        pb.applyExternalTorque(b, -1, (a[0] * mx + a[1] * my + a[2] * mz, b_[0] * mx + b_[1] * my + b_[2] * mz,
                                       c_[0] * mx + c_[1] * my + c_[2] * mz), _LINK_FRAME, c)
        pb.stepSimulation(c)

    def step_wrench(self, fx: float, fy: float, fz: float, mx: float, my: float, mz: float) -> None:
        """:meth:`apply` of the force (fx, fy, fz) and moment (mx, my, mz), then :meth:`step`
        (written out: the free-flight step with rotor drag)."""
        cx, cy, cz = self._c
        mx = mx - (cy * fz - cz * fy)
        my = my - (cz * fx - cx * fz)
        mz = mz - (cx * fy - cy * fx)
        a, b_, c_ = self._vt
        c, b = self.client, self.body
        pb.applyExternalForce(b, -1, (a[0] * fx + a[1] * fy + a[2] * fz, b_[0] * fx + b_[1] * fy + b_[2] * fz,
                                      c_[0] * fx + c_[1] * fy + c_[2] * fz), (0.0, 0.0, 0.0), _LINK_FRAME, c)
        pb.applyExternalTorque(b, -1, (a[0] * mx + a[1] * my + a[2] * mz, b_[0] * mx + b_[1] * my + b_[2] * mz,
                                       c_[0] * mx + c_[1] * my + c_[2] * mz), _LINK_FRAME, c)
        pb.stepSimulation(c)

    def step(self) -> None:
        pb.stepSimulation(self.client)

    def close(self) -> None:
        if self._ctx is not None:
            self._ctx.__exit__(None, None, None)
            self._ctx = None


def _vehicle_inertia(client: int, body: int):
    """Mass, centre of mass and inertia about it of every link together, in BIF coordinates."""
    c, b = client, body
    p0, q0 = pb.getBasePositionAndOrientation(b, physicsClientId=c)
    r0 = np.array(pb.getMatrixFromQuaternion(q0)).reshape(3, 3)
    links = [(pb.getDynamicsInfo(b, -1, physicsClientId=c), p0, q0)]
    for j in range(pb.getNumJoints(b, physicsClientId=c)):
        ls = pb.getLinkState(b, j, computeForwardKinematics=True, physicsClientId=c)
        links.append((pb.getDynamicsInfo(b, j, physicsClientId=c), ls[0], ls[1]))
    mass = sum(d[0] for d, _, _ in links)
    com_w = sum(d[0] * np.array(p) for d, p, _ in links) / mass
    inertia_w = np.zeros((3, 3))
    for d, p, o in links:
        r = np.array(pb.getMatrixFromQuaternion(o)).reshape(3, 3)
        off = np.array(p) - com_w
        inertia_w += r @ np.diag(d[2]) @ r.T + d[0] * (off @ off * np.eye(3) - np.outer(off, off))
    return mass, r0.T @ (com_w - np.array(p0)), r0.T @ inertia_w @ r0
