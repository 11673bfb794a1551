"""Control allocation: collective thrust and body moment to rotor thrusts, within the PWM cap.

The allocation matrix is built from the rotor positions and spin directions of the model: rotor
i at (x_i, y_i, z_i) pushing T_i along body z gives the moment (y_i T_i, -x_i T_i, 0), and its
drag gives -spin_i c_f T_i about z (a rotor spinning counter-clockwise seen from above twists
the body clockwise). For a "+" layout with spins (-1, +1, -1, +1) this is the paper's eq. (1).
During a collision the arm is shorter; like the paper (footnote to eq. (1)), the mixer keeps the
nominal geometry.

Saturation keeps thrust first: the collective thrust is held (clipped to what the cap allows),
then the roll/pitch moment is scaled down until every rotor fits in [0, cap], then the yaw
moment. No rotor is ever asked for more than the cap.
"""

from __future__ import annotations

import math

import numpy as np

from .messages import RotorCommand, WrenchCommand
from .params import VehicleParams


def allocation_matrix(vehicle: VehicleParams) -> np.ndarray:
    """The matrix B with (f, M1, M2, M3) = B (T_1, ..., T_n).

    Parameters
    ----------
    vehicle
        Rotor positions, spins and the torque-to-thrust coefficient c_f.

    Returns
    -------
    numpy.ndarray
        4 x n; column i is (1, y_i, -x_i, -spin_i c_f).
    """
    cf = vehicle.torque_to_thrust_m
    rotors = zip(vehicle.rotor_positions_m, vehicle.spins, strict=True)
    cols = [(1.0, p[1], -p[0], -s * cf) for p, s in rotors]
    return np.array(cols, dtype=float).T


def px4_torque_scale(b: np.ndarray, full_thrust_n: float) -> tuple[float, float, float]:
    """N·m per unit of PX4's normalized roll, pitch and yaw torque.

    PX4's control allocation (``ControlAllocationPseudoInverse``, ``normalize_rpy``) scales
    the pseudo-inverse of the effectiveness matrix, in actuator outputs (1 = full thrust) per
    N·m, so that a unit roll or pitch command moves the actuators by a root-mean-square of
    sqrt(1/2) over the rotors that take part (the same scale for roll and pitch, the larger of
    the two), and a unit yaw command moves the most-used actuator by 1. A unit normalized
    torque therefore makes 1/scale N·m. Full output here is the PWM cap.

    Parameters
    ----------
    b
        Allocation matrix (4 x n), N and N·m per N of rotor thrust.
    full_thrust_n
        Rotor thrust at full actuator output (the cap).

    Returns
    -------
    tuple of float
        Roll, pitch, yaw: N·m per unit normalized torque (for the ARQ about 1.76, 1.76 and
        0.28 N·m).
    """
    mix = np.linalg.pinv(b * full_thrust_n)  # n x 4: actuator outputs per (N, N·m)

    def rp_scale(col: np.ndarray) -> float:
        nz = int(np.sum(np.abs(col) > 1e-9))
        return float(np.sqrt(np.sum(col**2) / (nz / 2.0))) if nz else 1.0

    s_rp = max(rp_scale(mix[:, 1]), rp_scale(mix[:, 2]))
    s_y = float(np.max(mix[:, 3]))
    return (1.0 / s_rp, 1.0 / s_rp, 1.0 / s_y)


class Mixer:
    """Rotor thrusts from a wrench, thrust first, never above the PWM cap.

    Parameters
    ----------
    vehicle
        The airframe (nominal rotor positions are used even while an arm is compressed).
    """

    def __init__(self, vehicle: VehicleParams) -> None:
        b = allocation_matrix(vehicle)
        if b.shape != (4, 4) or abs(np.linalg.det(b)) < 1e-12:
            raise ValueError("the allocation needs four rotors with an invertible layout")
        inv = np.linalg.inv(b)
        self.vehicle = vehicle
        self.matrix = b
        # The four columns of B⁻¹ (thrust, roll, pitch, yaw) end to end as floats, unpacked in one
        # step by :meth:`thrusts`: the per-call work stays in plain Python.
        self._inv_columns = tuple(float(v) for v in inv.T.ravel())
        self.cap_n = vehicle.thrust_cap_per_rotor_n
        # The largest collective thrust with every rotor within the cap and no moment.
        self.max_collective_n = self.cap_n / max(self._inv_columns[:4])
        # Largest moment about each axis the rotors can make within [0, cap] (two at the cap,
        # two at zero for an X).
        self.max_moment_n_m = tuple(
            float(sum(self.cap_n * max(0.0, b[axis, i]) for i in range(4))) for axis in (1, 2, 3)
        )
        self.normalized_torque_scale_n_m = px4_torque_scale(b, self.cap_n)

    def mix(self, wrench: WrenchCommand) -> RotorCommand:
        """Rotor thrusts for a wrench.

        Parameters
        ----------
        wrench
            Collective thrust (N) and body moment (N·m). A non-finite entry gives zero moment
            on that axis (and zero thrust if the thrust is not finite): a NaN never reaches
            a rotor.

        Returns
        -------
        RotorCommand
            Thrust per rotor in [0, cap]; ``saturated`` when a moment had to be reduced.
        """
        thrust, saturated = self.thrusts(wrench.thrust_n, *wrench.moment_n_m)
        return RotorCommand(wrench.t, thrust, saturated)

    def thrusts(self, f: float, mx: float, my: float, mz: float) -> tuple[tuple[float, ...], bool]:
        """:meth:`mix` on plain floats (the inner loop's path): the four thrusts and whether a
        moment had to be reduced."""
        # Runs at the inner-loop rate: written out per rotor (four, checked in __init__), on
        # locals, in the same operations and order as the allocation B⁻¹ (f, M).
        if not math.isfinite(f + mx + my + mz):
            # A sum is finite only if every term is: one test in the common case.
            if not math.isfinite(f):
                f = 0.0
            if not math.isfinite(mx):
                mx = 0.0
            if not math.isfinite(my):
                my = 0.0
            if not math.isfinite(mz):
                mz = 0.0
        f_max = self.max_collective_n
        f = 0.0 if f < 0.0 else (f_max if f > f_max else f)
        cap = self.cap_n
        uf0, uf1, uf2, uf3, ux0, ux1, ux2, ux3, uy0, uy1, uy2, uy3, uz0, uz1, uz2, uz3 = self._inv_columns
        b0, b1, b2, b3 = f * uf0, f * uf1, f * uf2, f * uf3
        r0, r1, r2, r3 = mx * ux0 + my * uy0, mx * ux1 + my * uy1, mx * ux2 + my * uy2, mx * ux3 + my * uy3
        s_rp = _largest_scale(b0, b1, b2, b3, r0, r1, r2, r3, cap)
        b0, b1, b2, b3 = b0 + s_rp * r0, b1 + s_rp * r1, b2 + s_rp * r2, b3 + s_rp * r3
        y0, y1, y2, y3 = mz * uz0, mz * uz1, mz * uz2, mz * uz3
        s_y = _largest_scale(b0, b1, b2, b3, y0, y1, y2, y3, cap)
        v0, v1, v2, v3 = b0 + s_y * y0, b1 + s_y * y1, b2 + s_y * y2, b3 + s_y * y3
        thrust = (0.0 if v0 < 0.0 else (cap if v0 > cap else v0), 0.0 if v1 < 0.0 else (cap if v1 > cap else v1),
                  0.0 if v2 < 0.0 else (cap if v2 > cap else v2), 0.0 if v3 < 0.0 else (cap if v3 > cap else v3))
        return thrust, s_rp < 1.0 or s_y < 1.0


def _largest_scale(b0: float, b1: float, b2: float, b3: float, d0: float, d1: float, d2: float, d3: float,
                   cap: float) -> float:
    """Largest s in [0, 1] with 0 <= b_i + s d_i <= cap for the four rotors (b is feasible).

    Unrolled over the rotors (the inner loop calls it twice a tick); each rotor lowers s only
    if its own bound binds at the s the previous rotors left.
    """
    s = 1.0
    if d0 > 0.0:
        room = cap - b0
        if room < s * d0:
            s = (room if room > 0.0 else 0.0) / d0
    elif d0 < 0.0 and b0 < -s * d0:
        s = (b0 if b0 > 0.0 else 0.0) / -d0
    if d1 > 0.0:
        room = cap - b1
        if room < s * d1:
            s = (room if room > 0.0 else 0.0) / d1
    elif d1 < 0.0 and b1 < -s * d1:
        s = (b1 if b1 > 0.0 else 0.0) / -d1
    if d2 > 0.0:
        room = cap - b2
        if room < s * d2:
            s = (room if room > 0.0 else 0.0) / d2
    elif d2 < 0.0 and b2 < -s * d2:
        s = (b2 if b2 > 0.0 else 0.0) / -d2
    if d3 > 0.0:
        room = cap - b3
        if room < s * d3:
            s = (room if room > 0.0 else 0.0) / d3
    elif d3 < 0.0 and b3 < -s * d3:
        s = (b3 if b3 > 0.0 else 0.0) / -d3
    return s
