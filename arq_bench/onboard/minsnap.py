"""Minimum-snap polynomial trajectories (Mellinger & Kumar 2011; Richter, Bry & Roy 2016).

This module owns the recovery trajectory of the paper ("Recovery Control Design") and the
multi-waypoint trajectories the rigs fly into obstacles:

* per axis and per segment a polynomial P(t) = Σ_{i=0}^{9} c_i t^i (10 coefficients, local
  time from the start of the segment);
* cost J = ∫_0^T (P⁽⁴⁾)² dt = cᵀ Q c with the exact Hessian
  ``Q_ij = [i!/(i-4)!][j!/(j-4)!] T^(i+j-7)/(i+j-7)`` for i, j >= 4 (zero otherwise);
* equality constraints A c = b, solved as the equality-constrained QP it is, through its KKT
  system ``[2Q Aᵀ; A 0][c; λ] = [0; b]``;
* the paper's single segment: x(0) = x0, ẋ(0) = v0, x(T) = x_d, ẋ(T) = 0, ẍ(T) = 0 and ẍ(0)
  free (mocap gives no acceleration); yaw is held.

The duration: :func:`segment_time` (a velocity-ramp heuristic) gives a first T, which
:func:`min_snap_within_limits` lengthens until the polynomial's own peak speed and acceleration
(:func:`peak_speed_and_acceleration`, exact) respect the limits, as time-allocation methods
scale segment times until the trajectory is feasible (Mellinger & Kumar 2011, Sec. IV;
Richter, Bry & Roy 2016). Numpy is used freely here: a plan is made once per recovery, not
every control tick.
"""

from __future__ import annotations

import bisect
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P

from .messages import TrackingReference

N_COEFFS = 10
"""Coefficients per axis and segment (degree 9), as in the paper."""


def _falling(j: int, k: int) -> float:
    """j!/(j-k)! (0 when k > j)."""
    if k > j:
        return 0.0
    out = 1.0
    for m in range(j - k + 1, j + 1):
        out *= m
    return out


def snap_hessian(duration: float, n_coeffs: int = N_COEFFS) -> np.ndarray:
    """Exact Hessian Q of ∫_0^T (P⁽⁴⁾(t))² dt in the ascending coefficients of P.

    Parameters
    ----------
    duration
        T (s), > 0.
    n_coeffs
        Number of coefficients (10 for the paper's degree-9 polynomials).

    Returns
    -------
    numpy.ndarray
        Symmetric positive semi-definite (n, n) matrix; J = cᵀ Q c.
    """
    q = np.zeros((n_coeffs, n_coeffs))
    for i in range(4, n_coeffs):
        for j in range(4, n_coeffs):
            p = i + j - 7
            q[i, j] = _falling(i, 4) * _falling(j, 4) * duration**p / p
    return q


def derivative_row(t: float, k: int, n_coeffs: int = N_COEFFS) -> np.ndarray:
    """Row r with r · c = P⁽ᵏ⁾(t)."""
    return np.array([_falling(j, k) * t ** (j - k) if j >= k else 0.0 for j in range(n_coeffs)])


@dataclass(frozen=True)
class PolynomialTrajectory:
    """A piecewise-polynomial trajectory in 1 to 3 dimensions.

    Attributes
    ----------
    coefficients
        Shape (segments, dims, 10), ascending powers of the segment's local time.
    durations
        Shape (segments,), seconds.
    t_start
        Absolute time of the start (s); :meth:`reference` takes absolute time.
    yaw
        Held yaw (rad).

    Outside [t_start, t_start + duration] the trajectory is evaluated at the nearest end, so
    after the end it holds its final state.
    """

    coefficients: np.ndarray
    durations: np.ndarray
    t_start: float = 0.0
    yaw: float = 0.0

    @functools.cached_property
    def duration(self) -> float:
        return float(np.sum(self.durations))

    @functools.cached_property
    def dims(self) -> int:
        return int(self.coefficients.shape[1])

    def derivative(self, t: float, k: int) -> np.ndarray:
        """k-th derivative of every axis at absolute time t; shape (dims,)."""
        seg, local = self._locate(t)
        return self.coefficients[seg] @ derivative_row(local, k)

    def position(self, t: float) -> np.ndarray:
        return self.derivative(t, 0)

    def velocity(self, t: float) -> np.ndarray:
        return self.derivative(t, 1)

    def acceleration(self, t: float) -> np.ndarray:
        return self.derivative(t, 2)

    def jerk(self, t: float) -> np.ndarray:
        return self.derivative(t, 3)

    def snap(self, t: float) -> np.ndarray:
        return self.derivative(t, 4)

    def cost(self) -> float:
        """Σ over segments and axes of cᵀ Q c = ∫ (P⁽⁴⁾)² dt."""
        total = 0.0
        for seg, dur in enumerate(self.durations):
            q = snap_hessian(float(dur), self.coefficients.shape[2])
            for c in self.coefficients[seg]:
                total += float(c @ q @ c)
        return total

    def reference(self, t: float) -> TrackingReference:
        """The controller's reference at absolute time t (needs 3 dimensions)."""
        if self.dims != 3:
            raise ValueError("a tracking reference needs a 3-D trajectory")
        seg, local = self._locate(t)
        # Every derivative up to snap in one product (runs at the control rate).
        rows = _FALLING_TABLE * (local ** _POWERS)[_SHIFTS]
        d = (self.coefficients[seg] @ rows.T).T.tolist()
        return TrackingReference(float(t), tuple(d[0]), tuple(d[1]), tuple(d[2]), tuple(d[3]), tuple(d[4]),
                                 self.yaw)

    @functools.cached_property
    def _edges(self) -> tuple[float, ...]:
        return tuple(float(e) for e in np.cumsum(self.durations))

    @functools.cached_property
    def _segment_starts(self) -> tuple[float, ...]:
        """Start of each segment, relative to t_start: its end minus its duration, as floats
        once (the per-call numpy scalar read cost more than the rest of :meth:`_locate`)."""
        return tuple(e - float(d) for e, d in zip(self._edges, self.durations, strict=True))

    def _locate(self, t: float) -> tuple[int, float]:
        """The segment and its local time for absolute time t (clamped to the trajectory)."""
        edges = self._edges
        tau = float(t) - self.t_start
        # min(max(tau, 0.0), end) written as the comparisons the builtins make (it runs at the
        # control rate; the builtins' calls cost more than the comparisons).
        end = edges[-1]
        tau = 0.0 if 0.0 > tau else tau
        tau = end if end < tau else tau
        seg = bisect.bisect_right(edges, tau)
        last = len(edges) - 1
        seg = last if last < seg else seg
        return seg, tau - self._segment_starts[seg]


_FALLING_TABLE = np.array([[_falling(j, k) for j in range(N_COEFFS)] for k in range(5)])
"""j!/(j-k)! for k = 0..4 (position to snap) and j = 0..9."""
_POWERS = np.arange(N_COEFFS, dtype=float)
_SHIFTS = np.array([[max(j - k, 0) for j in range(N_COEFFS)] for k in range(5)])
"""The power of t in d^k/dt^k of t^j (where _FALLING_TABLE is not zero)."""


def _as_axes(value, dims: int | None = None) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if np.ndim(value) == 0 and dims is not None:
        arr = np.full(dims, float(value))  # a scalar applies to every axis
    if arr.ndim != 1 or (dims is not None and arr.shape[0] != dims):
        raise ValueError(f"expected a scalar or a {dims or 'n'}-vector, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"non-finite boundary value {arr}")
    return arr


def solve_kkt(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve min cᵀ Q c s.t. A c = b through ``[2Q Aᵀ; A 0][c; λ] = [0; b]``.

    ``b`` may have several columns (one per axis); returns c with the same number of columns.
    """
    n, m = q.shape[0], a.shape[0]
    kkt = np.zeros((n + m, n + m))
    kkt[:n, :n] = 2.0 * q
    kkt[:n, n:] = a.T
    kkt[n:, :n] = a
    rhs = np.zeros((n + m,) + b.shape[1:])
    rhs[n:] = b
    sol = np.linalg.solve(kkt, rhs)
    return sol[:n]


def min_snap(
    x0, v0, xd, T: float, t_start: float = 0.0, yaw: float = 0.0  # noqa: N803 (the paper's T)
) -> PolynomialTrajectory:
    """The paper's single minimum-snap segment, per axis.

    Parameters
    ----------
    x0, v0
        Position and velocity at the start (scalar or vector; a(0) is left free).
    xd
        Goal position; the goal velocity and acceleration are zero.
    T
        Duration (s); see :func:`segment_time` for the rule the supervisor uses.
    t_start
        Absolute start time (s).
    yaw
        Held yaw (rad).

    Returns
    -------
    PolynomialTrajectory
        One segment; ``coefficients[0, axis]`` are the 10 ascending coefficients.

    Examples
    --------
    >>> from arq_bench import min_snap
    >>> traj = min_snap(0.0, 2.0, -0.5, 2.0)          # NOTES.md reference case
    >>> [round(float(c), 5) for c in traj.coefficients[0, 0, :4]]
    [0.0, 2.0, -3.40625, 1.36979]
    >>> round(traj.cost(), 4)
    99.2578
    """
    x0a = _as_axes(x0)
    dims = x0a.shape[0]
    v0a, xda = _as_axes(v0, dims), _as_axes(xd, dims)
    if not (T > 0 and math.isfinite(T)):
        raise ValueError(f"duration T must be positive and finite, got {T}")
    t = float(T)
    a = np.array([derivative_row(0.0, 0), derivative_row(0.0, 1),
                  derivative_row(t, 0), derivative_row(t, 1), derivative_row(t, 2)])
    b = np.array([x0a, v0a, xda, np.zeros(dims), np.zeros(dims)])
    c = solve_kkt(snap_hessian(t), a, b)  # (10, dims)
    return PolynomialTrajectory(c.T[None, :, :].copy(), np.array([t]), float(t_start), float(yaw))


def min_snap_waypoints(
    waypoints: Sequence[Sequence[float]] | np.ndarray,
    durations: Sequence[float],
    v0=0.0,
    a0=None,
    v_end=0.0,
    a_end=0.0,
    t_start: float = 0.0,
    yaw: float = 0.0,
    continuity: int = 6,
) -> PolynomialTrajectory:
    """Minimum snap through waypoints, with continuous derivatives at the interior ones.

    Parameters
    ----------
    waypoints
        (K+1, dims) positions, first the start; each is reached at the end of its segment.
    durations
        K segment durations (s).
    v0, a0
        Start velocity and acceleration (``a0=None`` leaves it free, as the paper does).
    v_end, a_end
        End velocity and acceleration (non-zero for approaches that run into an obstacle).
    continuity
        Derivatives 1..continuity are continuous at interior waypoints, 2 to 8 (6 by default:
        the minimum-snap optimum of degree-9 pieces is C⁶ at free knots; from 3 on the natural
        conditions make it C⁶ anyway).

    Returns
    -------
    PolynomialTrajectory
        K segments, cost Σ ∫ (P⁽⁴⁾)² dt minimal under the constraints.
    """
    wp = np.asarray(waypoints, dtype=float)
    if wp.ndim == 1:
        wp = wp[:, None]
    if wp.ndim != 2 or wp.shape[0] < 2 or not np.all(np.isfinite(wp)):
        raise ValueError("waypoints must be a finite (K+1, dims) array with K >= 1")
    durs = np.asarray(durations, dtype=float)
    k_seg, dims = wp.shape[0] - 1, wp.shape[1]
    if durs.shape != (k_seg,) or not np.all(durs > 0) or not np.all(np.isfinite(durs)):
        raise ValueError(f"need {k_seg} positive finite durations, got {durations}")
    if not 2 <= continuity <= 8:
        # Below 2 the knots leave part of each piece's cubic (the snap's null space) free: the
        # KKT system is singular from three segments on (two with continuity 0).
        raise ValueError(f"continuity must be between 2 and 8, got {continuity}")
    n = N_COEFFS
    rows, rhs = [], []

    def row(seg: int, t: float, k: int, sign: float = 1.0) -> np.ndarray:
        r = np.zeros(k_seg * n)
        r[seg * n:(seg + 1) * n] = sign * derivative_row(t, k)
        return r

    rows += [row(0, 0.0, 0), row(0, 0.0, 1)]
    rhs += [wp[0], _as_axes(v0, dims)]
    if a0 is not None:
        rows.append(row(0, 0.0, 2))
        rhs.append(_as_axes(a0, dims))
    for s in range(k_seg - 1):
        rows += [row(s, durs[s], 0), row(s + 1, 0.0, 0)]
        rhs += [wp[s + 1], wp[s + 1]]
        for k in range(1, continuity + 1):
            rows.append(row(s, durs[s], k) + row(s + 1, 0.0, k, -1.0))
            rhs.append(np.zeros(dims))
    last = k_seg - 1
    rows += [row(last, durs[last], 0), row(last, durs[last], 1), row(last, durs[last], 2)]
    rhs += [wp[-1], _as_axes(v_end, dims), _as_axes(a_end, dims)]
    q = np.zeros((k_seg * n, k_seg * n))
    for s in range(k_seg):
        q[s * n:(s + 1) * n, s * n:(s + 1) * n] = snap_hessian(float(durs[s]))
    c = solve_kkt(q, np.array(rows), np.array(rhs))  # (K*n, dims)
    coeffs = c.T.reshape(dims, k_seg, n).transpose(1, 0, 2).copy()
    return PolynomialTrajectory(coeffs, durs.copy(), float(t_start), float(yaw))


def _ramp_time(distance: float, v_max: float, a_max: float) -> float:
    """Rest-to-rest time of a velocity ramp (mav_trajectory_generation,
    ``estimateSegmentTimesVelocityRamp``): accelerate at a_max, cruise at v_max, brake."""
    if distance < v_max * v_max / a_max:
        return 2.0 * math.sqrt(distance / a_max)
    return 2.0 * v_max / a_max + (distance - v_max * v_max / a_max) / v_max


def segment_time(x0, v0, xd, v_max: float, a_max: float, t_min: float = 0.0) -> float:
    """Duration T of a recovery segment from a maximum velocity and acceleration.

    The rule: brake the start velocity to rest at ``a_max`` (time |v0|/a_max, distance
    |v0|²/(2 a_max) along v0), then a rest-to-rest velocity ramp (accelerate at a_max, cruise
    at v_max, brake) from that stopping point to the goal; T is the sum, at least ``t_min``.
    The velocity ramp is the heuristic of Richter, Bry & Roy (2016) as implemented in ethz-asl
    mav_trajectory_generation; it assumes rest at both ends, hence the braking phase for v0
    (which the paper's recovery, starting at the velocity at detection, needs). Like any
    such heuristic it sets T, it does not certify the polynomial's peaks.

    Parameters
    ----------
    x0, v0, xd
        Start position, start velocity, goal (same dimension).
    v_max, a_max
        Limits (``recovery.max_velocity_m_s``, ``recovery.max_acceleration_m_s2``).
    t_min
        Floor on T (``recovery.min_duration_s``).

    Returns
    -------
    float
        T in seconds.
    """
    x0a = _as_axes(x0)
    v0a, xda = _as_axes(v0, x0a.shape[0]), _as_axes(xd, x0a.shape[0])
    if not (v_max > 0 and a_max > 0):
        raise ValueError("v_max and a_max must be positive")
    speed = float(np.linalg.norm(v0a))
    t_brake = speed / a_max
    stop = x0a + v0a * (speed / (2.0 * a_max))
    distance = float(np.linalg.norm(xda - stop))
    return max(t_brake + _ramp_time(distance, v_max, a_max), t_min)


def _peak_norm(coefficients: np.ndarray, duration: float) -> float:
    """max over [0, T] of the Euclidean norm of a vector polynomial (rows: ascending coefficients
    per axis): at an end or at a real root of the derivative of its squared norm, found in
    normalized time s = t / T (well scaled for any T)."""
    c = coefficients * duration ** np.arange(coefficients.shape[1])  # P(T s) in powers of s
    sq = np.zeros(1)
    for row in c:
        sq = P.polyadd(sq, P.polymul(row, row))
    candidates = [0.0, 1.0]
    slope = P.polytrim(P.polyder(sq), 0.0)
    if slope.size > 1 and np.any(slope):
        # A maximum inside is a simple real root of the slope; a simple real root stays real
        # (complex roots come in pairs), so a small imaginary part is only round-off.
        roots = P.polyroots(slope)
        candidates += [float(r.real) for r in roots if abs(r.imag) < 1e-7 and 0.0 < r.real < 1.0]
    return math.sqrt(max(0.0, float(np.max(P.polyval(np.array(candidates), sq)))))


def peak_speed_and_acceleration(trajectory: PolynomialTrajectory) -> tuple[float, float]:
    """The largest speed |ẋ| and acceleration |ẍ| of a trajectory over its whole duration.

    Parameters
    ----------
    trajectory
        Any :class:`PolynomialTrajectory` (norms over its axes; every segment).

    Returns
    -------
    (speed, acceleration)
        m/s and m/s², exact up to round-off: each is the largest of the norm at the segment
        ends and at the real roots of the derivative of its square inside.
    """
    speed = acceleration = 0.0
    for seg, duration in enumerate(trajectory.durations):
        coeffs = trajectory.coefficients[seg]
        vel = np.array([P.polyder(c, 1) for c in coeffs])
        acc = np.array([P.polyder(c, 2) for c in coeffs])
        speed = max(speed, _peak_norm(vel, float(duration)))
        acceleration = max(acceleration, _peak_norm(acc, float(duration)))
    return speed, acceleration


LIMIT_SLACK = 1e-9
"""Relative round-off allowed on a peak against its limit (a start speed at v_max is on it)."""
DURATION_TOLERANCE = 0.01
"""Relative precision of the shortest feasible T that :func:`min_snap_within_limits` searches."""


def min_snap_within_limits(
    x0, v0, xd, v_max: float, a_max: float, t_min: float = 0.0, t_start: float = 0.0, yaw: float = 0.0
) -> PolynomialTrajectory:
    """The paper's single segment with T long enough that its peaks respect the limits.

    T starts at :func:`segment_time` (at least ``t_min``) and is lengthened until the segment's
    peak acceleration is at most ``a_max`` and its peak speed at most ``max(v_max, |v0|)``
    (a segment that starts faster than v_max cannot be slower at its start; it is then never
    faster than it starts): doubled until feasible, then the shortest feasible T bisected to
    :data:`DURATION_TOLERANCE`. The peaks fall as T grows (the acceleration like 1/T with the
    start velocity's share and 1/T² with the displacement's), so a feasible T always exists;
    the segment returned is one whose peaks were checked.

    Parameters
    ----------
    x0, v0, xd
        Start position and velocity (a(0) free), goal (reached at rest).
    v_max, a_max
        ``recovery.max_velocity_m_s``, ``recovery.max_acceleration_m_s2``.
    t_min
        Floor on T (``recovery.min_duration_s``).
    t_start, yaw
        As for :func:`min_snap`.

    Returns
    -------
    PolynomialTrajectory
        One segment within the limits.
    """
    t_lo = segment_time(x0, v0, xd, v_max, a_max, t_min)
    speed_limit = max(v_max, float(np.linalg.norm(_as_axes(v0))))

    def plan(duration: float) -> tuple[PolynomialTrajectory, bool]:
        traj = min_snap(x0, v0, xd, duration, t_start, yaw)
        speed, acceleration = peak_speed_and_acceleration(traj)
        ok = speed <= speed_limit * (1.0 + LIMIT_SLACK) and acceleration <= a_max * (1.0 + LIMIT_SLACK)
        return traj, ok

    best, ok = plan(t_lo)
    if ok:
        return best
    t_hi = t_lo
    while not ok:
        t_lo, t_hi = t_hi, 2.0 * t_hi
        best, ok = plan(t_hi)
    while t_hi - t_lo > DURATION_TOLERANCE * t_hi:
        mid = 0.5 * (t_lo + t_hi)
        traj, ok = plan(mid)
        if ok:
            best, t_hi = traj, mid
        else:
            t_lo = mid
    return best
