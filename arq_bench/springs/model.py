"""The impact of a compliant arm on an obstacle: a piecewise-linear model built with python-control.

The chain, along the impact direction (positive towards the obstacle, origin where the cage
first touches)::

    body M_b --[absorber: F0, k, c, travel 0..stroke]-- sliding part m_a --[cage k_c]-- obstacle

``x_b`` is the body's displacement, ``x_a`` the sliding part's (the cage's deflection while it
touches), ``q = x_b - x_a`` the absorber's compression along the impact. The sliding part may
also move across the impact as the chain compresses: by ``s q`` (``sideways_ratio`` ``s``;
two arms at ``alpha`` to the impact, their cages sliding along the wall: ``s = tan alpha``). Its
kinetic energy is then ``m_a (x_a'^2 + s^2 q'^2) / 2``, so body and sliding part are coupled by
the mass matrix

    M = [[M_b + m_s, -m_s], [-m_s, m_a + m_s]],   m_s = m_a s^2  (:attr:`ImpactChain.mass_matrix`)

in every piece where the arm slides, and the wall's Coulomb friction ``mu`` on that sideways
motion acts on the compression as ``mu s N`` against its rate (``N`` the cage's force). The
absorber is piecewise: a preloaded spring holds the arm on its outer stop until the push
exceeds the preload, and the travel ends on the inner (hard) stop. Each piece is a linear
time-invariant system (``control.ss``):

* ``held`` (the arm not moving, ``q`` fixed: on its outer stop, on the hard stop, or held
  by the wall's friction): the whole vehicle ``M = M_b + m_a`` on the cage,
  ``M x_a'' = -k_c x_a - c_c x_a'``. The arm must pass ``F_int = (k_c x_a + c_c x_a') M_b / M``
  to carry the body; it starts to compress when ``F_int`` exceeds ``F0 + k q + mu s N`` (not on
  the hard stop) and to extend when it falls below ``F0 + k q - mu s N`` (not on the outer stop).
* ``contact`` (arm sliding, cage touching): four states ``[x_b, v_b, x_a, v_a]``,
  ``M [x_b'', x_a'']^T = [-P, P - N]`` with ``P = F0 + k q + c q' + sign(q') mu s N`` and
  ``N = k_c x_a + c_c x_a'``; the preload is the system's constant input. With friction the
  piece is split by the sign of ``q'``; where ``q'`` returns to zero the arm is ``held`` or turns.
* ``free`` (arm sliding, cage off the obstacle): the same without the cage; the arm returns.

A stop is inelastic (the relative velocity is lost, the momentum along the impact
``M_b v_b + m_a v_a`` kept), the cage cannot pull (it leaves the obstacle when its force
returns to zero). Each piece is discretised exactly (zero-order hold with the held inputs as
constant states, the matrix exponential ``control.sample_system`` would give) on a fine grid
(``|lambda| dt = 0.08`` for its fastest mode); a switch is found between two grid samples on
the cubic Hermite interpolant of the state, as the zero of its event function, each function
in the unit of what it compares (metres of deflection, newtons of force). Time to full stop
is the first time ``v_b <= 0`` (``com_full_stop_s``: the whole vehicle's centre of mass),
contact duration the last time the cage touches, rebound the vehicle's centre-of-mass speed
once it is free, the return time the last time the compression is above
``RETURN_TOLERANCE`` of the stroke.

For the ideal absorber (``m_a -> 0``, ``k_c -> oo``, ``F0 = 0``) this is the mass-spring-damper
``M x'' + c x' + k x = 0`` hit at ``v`` that leaves the obstacle when its contact force
``k x + c x'`` returns to zero; :func:`msd_closed_form` gives it in closed form (the tests
compare the two).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np

RETURN_TOLERANCE = 0.02
"""The arm is back at nominal length once its compression stays below this share of the stroke."""
OMEGA_DT = 0.08
"""Grid step of each piece: |lambda_max| dt (the fastest mode sampled about 80 times a period)."""
SEGMENT_STEPS = 400
MAX_TIME_S = 5.0
MAX_SWITCHES = 200


@dataclass(frozen=True)
class ImpactChain:
    """The one-dimensional chain of the module docstring (SI units).

    Parameters
    ----------
    body_mass_kg : mass that does not slide, ``M_b``
    sliding_mass_kg : the sliding part(s) in contact, ``m_a`` (> 0)
    stiffness_n_m, damping_n_s_m, preload_n : the absorber, along the impact direction
    cage_stiffness_n_m : the cage's own compliance in series, ``k_c``
    stroke_m : travel of the absorber along the impact direction
    cage_damping_n_s_m : the cage's damping in parallel with ``k_c`` (a Kelvin-Voigt contact
        that cannot pull: it leaves the obstacle when ``k_c x_a + c_c x_a'`` returns to zero)
    cage_points : a progressive cage instead of the single spring ``k_c``, ``c_c``: contact points
        ``(gap_m, stiffness_n_m, damping_n_s_m)``, each touching once the cage's deflection
        ``x_a`` passes its gap and pushing with ``k_i (x_a - gap_i) + c_i x_a'``, never pulling
        (per point). Empty: the single point ``(0, k_c, c_c)``.
    sideways_ratio : how far the sliding part moves across the impact per unit of compression
        along it, ``s`` (0 head-on; ``tan alpha`` for arms at ``alpha`` whose cages slide along
        the obstacle)
    wall_friction : Coulomb friction ``mu`` of the cage on the obstacle against that sideways
        motion (acts on the compression as ``mu s`` times the cage's force)
    """

    body_mass_kg: float
    sliding_mass_kg: float
    stiffness_n_m: float
    damping_n_s_m: float
    preload_n: float
    cage_stiffness_n_m: float
    stroke_m: float
    cage_damping_n_s_m: float = 0.0
    cage_points: tuple = ()
    sideways_ratio: float = 0.0
    wall_friction: float = 0.0

    @property
    def total_mass_kg(self) -> float:
        return self.body_mass_kg + self.sliding_mass_kg

    @property
    def sideways_mass_kg(self) -> float:
        """``m_s = m_a s^2``: the sliding part's inertia across the impact, seen on the compression."""
        return self.sliding_mass_kg * self.sideways_ratio ** 2

    @property
    def mass_matrix(self) -> np.ndarray:
        """The mass matrix of ``(x_b, x_a)`` while the arm slides (module docstring)."""
        mb, ma, ms = self.body_mass_kg, self.sliding_mass_kg, self.sideways_mass_kg
        return np.array([[mb + ms, -ms], [-ms, ma + ms]])

    @property
    def friction_ratio(self) -> float:
        """``mu s``: the friction force on the compression per newton of the cage's force."""
        return self.wall_friction * self.sideways_ratio

    @property
    def return_mass_kg(self) -> float:
        """The free arm's mass on the compression: the reduced mass ``m_a M_b / M`` plus ``m_s``."""
        return self.sliding_mass_kg * self.body_mass_kg / self.total_mass_kg + self.sideways_mass_kg

    @property
    def cage_groups(self) -> tuple[tuple[float, float, float], ...]:
        """The cage's contact points merged by gap, nearest first: ``(gap_m, k, c)``, the first at gap 0.

        Points at the same gap with the same ``c / k`` push and let go together, so they add
        exactly (per-point clipping of the merged point is that of each)."""
        pts = self.cage_points or ((0.0, self.cage_stiffness_n_m, self.cage_damping_n_s_m),)
        g0 = min(p[0] for p in pts)
        merged: dict = {}
        for g, k, c in pts:
            key = round(float(g) - g0, 12)
            kk, cc = merged.get(key, (0.0, 0.0))
            merged[key] = (kk + float(k), cc + float(c))
        return tuple((g, k, c) for g, (k, c) in sorted(merged.items()))


@dataclass
class ImpactResponse:
    """What one impact does (SI units; times from first contact).

    ``t``, ``q``, ``v_b``, ``deflection`` (the cage's force, N), ``force`` (absorber) and ``deceleration`` (body)
    are the whole response on the concatenated grids of the pieces.
    """

    speed_m_s: float
    peak_compression_m: float
    peak_absorber_force_n: float
    peak_cage_force_n: float
    peak_deceleration_m_s2: float
    full_stop_s: float | None
    contact_duration_s: float | None
    rebound_speed_m_s: float | None
    restitution: float | None
    return_time_s: float | None
    hard_stop_reached: bool
    t: np.ndarray = field(repr=False)
    q: np.ndarray = field(repr=False)
    v_b: np.ndarray = field(repr=False)
    deflection: np.ndarray = field(repr=False)
    force: np.ndarray = field(repr=False)
    deceleration: np.ndarray = field(repr=False)
    pieces: list[str] = field(default_factory=list, repr=False)
    v_com: np.ndarray | None = field(default=None, repr=False)
    """The whole vehicle's centre-of-mass velocity ``(M_b v_b + m_a v_a) / M`` on the same grid."""
    com_full_stop_s: float | None = None
    """First time the vehicle's centre of mass stops (``v_com <= 0``); ``full_stop_s`` is the body's."""
    deepest_engaged_gap_m: float = 0.0
    """The largest gap among the cage groups that touched (0 for a single-spring cage)."""


def _engaged_sums(chain: ImpactChain, engaged) -> tuple[float, float, float]:
    """``(sum k_i, sum c_i, sum k_i gap_i)`` of the engaged cage groups (indices into ``cage_groups``)."""
    groups = chain.cage_groups
    if engaged is True:
        engaged = [0]
    elif engaged is False:
        engaged = []
    kc = sum(groups[j][1] for j in engaged)
    cc = sum(groups[j][2] for j in engaged)
    fg = sum(groups[j][1] * groups[j][0] for j in engaged)
    return kc, cc, fg


def contact_system(chain: ImpactChain, cage=True, sense: int = 1) -> control.StateSpace:
    """The sliding piece as a state-space system.

    States ``[x_b, v_b, x_a, v_a]``, inputs the preload ``F0`` and the engaged cage points'
    offset ``F_gap = sum k_i gap_i`` (N, both held constant over a piece), outputs ``[q,
    absorber force, cage force, body deceleration]``. ``cage``: ``True`` the points that touch
    first (gap 0; the whole cage for a single-spring chain), ``False`` the ``free`` piece, or
    the indices of the engaged groups of :attr:`ImpactChain.cage_groups`. ``sense``: the sign
    of ``q'`` the wall's friction opposes (+1 compressing, -1 extending).
    """
    k, c = chain.stiffness_n_m, chain.damping_n_s_m
    kc, cc, _ = _engaged_sums(chain, cage)
    r = sense * chain.friction_ratio
    absorber = np.array([k, c, -k, -c])  # F_abs - F0, per state
    cage_force = np.array([0.0, 0.0, kc, cc])  # N + F_gap, per state
    push, push_u = absorber + r * cage_force, np.array([1.0, -r])  # absorber and friction on the compression
    cage_u = np.array([0.0, -1.0])
    minv = np.linalg.inv(chain.mass_matrix)
    acc = minv @ np.vstack([-push, push - cage_force])  # (x_b'', x_a'') per state
    acc_u = minv @ np.vstack([-push_u, push_u - cage_u])
    a = np.vstack([[0, 1, 0, 0], acc[0], [0, 0, 0, 1], acc[1]])
    b = np.vstack([[0, 0], acc_u[0], [0, 0], acc_u[1]])
    cm = np.vstack([[1, 0, -1, 0], absorber, cage_force, -acc[0]])
    d = np.vstack([[0, 0], [1, 0], cage_u, -acc_u[0]])
    return control.ss(a, b, cm, d, states=["x_b", "v_b", "x_a", "v_a"], inputs=["F0", "F_gap"],
                      outputs=["q", "F_abs", "F_cage", "a_body"])


def held_system(chain: ImpactChain, cage=True) -> control.StateSpace:
    """The ``held`` piece: the whole vehicle on the cage (``cage`` as in :func:`contact_system`).

    States ``[x_a, v]``, inputs ``[F0, F_gap]`` (the preload unused), outputs ``[cage force,
    deceleration]``."""
    m = chain.total_mass_kg
    kc, cc, _ = _engaged_sums(chain, cage)
    return control.ss([[0, 1], [-kc / m, -cc / m]], [[0, 0], [0, 1 / m]], [[kc, cc], [kc / m, cc / m]],
                      [[0, -1], [0, -1 / m]], states=["x_a", "v"], inputs=["F0", "F_gap"],
                      outputs=["F_cage", "a_body"])


def absorber_return_tf(chain: ImpactChain) -> control.TransferFunction:
    """Force on the free arm to its compression: ``1 / (mu s^2 + c s + k)``, ``mu`` the
    :attr:`~ImpactChain.return_mass_kg` (the reduced mass and the sideways inertia)."""
    return control.tf([1.0], [chain.return_mass_kg, chain.damping_n_s_m, chain.stiffness_n_m])


def modes(chain: ImpactChain) -> dict:
    """Natural frequencies and damping ratios (``control.damp``) of the contact (compressing) and free pieces.

    Returns a dict with ``contact`` and ``free``: lists of ``(wn rad/s, zeta)`` per mode,
    slowest first (one entry per complex pair), and ``absorber``: ``(wn, zeta)`` of the free
    arm's return and its ``control.step_info`` (settling time, overshoot)."""
    out = {}
    for name, sys in (("contact", contact_system(chain, True)), ("free", contact_system(chain, False))):
        # A rigid-body pole at exactly 0 makes control.damp divide 0 by 0 for its zeta (numpy's
        # RuntimeWarning on the user's terminal); that pole is dropped below, its zeta unused.
        with np.errstate(divide="ignore", invalid="ignore"):
            wn, zeta, poles = control.damp(sys, doprint=False)
        seen = []
        rigid = 1e-6 * float(np.max(wn))  # the free piece's rigid-body poles, 0 up to rounding of the mass matrix
        for w, z, p in sorted(zip(wn, zeta, poles), key=lambda r: r[0]):
            if w < rigid or (p.imag < 0):
                continue
            seen.append((float(w), float(z)))
        out[name] = seen
    tf = absorber_return_tf(chain)
    with np.errstate(divide="ignore", invalid="ignore"):  # (an undamped return: step_info's overshoot of 0/0)
        wn, zeta, _ = control.damp(tf, doprint=False)
        info = control.step_info(tf, SettlingTimeThreshold=RETURN_TOLERANCE)
    out["absorber"] = {"wn_rad_s": float(wn[0]), "zeta": float(zeta[0]),
                       "settling_time_s": float(info["SettlingTime"]), "overshoot_pct": float(info["Overshoot"])}
    return out


def _grid_dt(sys: control.StateSpace) -> float:
    lam = np.abs(np.linalg.eigvals(sys.A))
    return OMEGA_DT / max(float(lam.max()), 1e-6)


_PHI_CACHE: dict = {}
TAYLOR_ORDER = 18
"""Terms of the exponential's series once the matrix is scaled to a norm of at most 1/2
(remainder below 1e-22 of it)."""


def _expm(a: np.ndarray) -> np.ndarray:
    """``exp(a)`` of a small dense matrix: scaling and squaring on a Taylor series (Horner).

    The zero-order-hold discretisation of the augmented system ``[[A, B], [0, 0]] dt``, as
    ``control.sample_system`` makes it (the tests compare the two), with numpy's matrix
    products only: ``scipy.linalg.expm`` on these 6 x 6 matrices costs from 20 us to 20 ms
    depending on the BLAS threads it meets on a loaded machine."""
    norm = float(np.abs(a).sum(axis=0).max())
    squarings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    x = a / 2.0 ** squarings
    eye = np.eye(a.shape[0])
    e = eye
    for k in range(TAYLOR_ORDER, 0, -1):
        e = eye + (x @ e) / k
    for _ in range(squarings):
        e = e @ e
    return e


def _transition_stack(sys: control.StateSpace, dt: float) -> np.ndarray:
    """``Phi[i]`` maps ``[x(0); u]`` to ``[x(i dt); u]`` for a held input (``SEGMENT_STEPS + 1`` of them).

    The system is augmented with its input as a constant state and discretised exactly
    (zero-order hold, :func:`_expm`), so ``Phi[i] = Ad^i``: the same grid response
    as ``control.forced_response`` with a constant input (the tests check it), but evaluated
    for the whole segment at once instead of one step at a time (the powers of ``Ad`` by
    doubling: each block of them is the known ones times one power)."""
    key = (sys.A.tobytes(), sys.B.tobytes(), dt)
    phi = _PHI_CACHE.get(key)
    if phi is None:
        n, m = sys.A.shape[0], sys.B.shape[1]
        ad = _expm(np.block([[sys.A, sys.B], [np.zeros((m, n + m))]]) * dt)
        phi = np.empty((SEGMENT_STEPS + 1, n + m, n + m))
        phi[0] = np.eye(n + m)
        filled = 1  # phi[:filled] known; the next block is those times Ad^filled (a batched product)
        while filled <= SEGMENT_STEPS:
            step = phi[filled - 1] @ ad
            count = min(filled, SEGMENT_STEPS + 1 - filled)
            phi[filled:filled + count] = phi[:count] @ step
            filled += count
        if len(_PHI_CACHE) > 256:
            _PHI_CACHE.clear()
        _PHI_CACHE[key] = phi
    return phi


def _run_piece(sys, x0, u, dt, t0, fns, outputs, t_max=MAX_TIME_S):
    """Run one piece from ``x0`` with the held inputs ``u`` until an event function of ``fns`` falls to zero.

    Each ``fn(states, outputs)`` is positive before its event. Hands the samples before the
    event to ``outputs`` and returns ``(t_event, state at the event, index of the event)``, or
    ``(None, last state, None)`` at ``t_max``."""
    x = np.asarray(x0, dtype=float)
    u = np.atleast_1d(np.asarray(u, dtype=float))
    t = t0
    tgrid = np.arange(SEGMENT_STEPS + 1) * dt
    phi = _transition_stack(sys, dt)
    nx = x.size
    while t < t_max:
        z = phi @ np.concatenate([x, u])  # (steps, states + inputs): the grid response, inputs held
        xs = z[:, :nx].T
        ys = sys.C @ xs + (sys.D @ u)[:, None]
        g = np.array([f(xs, ys) for f in fns])
        fired = g <= 0.0
        fired[:, 0] = False
        hit = np.flatnonzero(fired.any(axis=0))
        n = int(hit[0]) if hit.size else len(tgrid)
        outputs(t + tgrid[:n], xs[:, :n], ys[:, :n])
        if hit.size:
            best, frac = None, 2.0
            for j in np.flatnonzero(fired[:, n]):
                a, b = g[j, n - 1], g[j, n]
                fj = float(np.clip(a / (a - b), 0.0, 1.0)) if a > b else 0.0
                if fj < frac:
                    best, frac = int(j), fj
            frac, xe = _refine_event(sys, u, dt, xs[:, n - 1], xs[:, n], fns[best], g[best, n - 1], g[best, n], frac)
            return t + tgrid[n - 1] + frac * dt, xe, best
        x = xs[:, -1]
        t += tgrid[-1]
    return None, x, None


EVENT_REFINE_STEPS = 3


def _refine_event(sys, u, dt, x0, x1, fn, g0, g1, frac):
    """The event between two grid samples: its fraction of the step and the state there.

    The state between the samples is the cubic Hermite interpolant of the two samples and their
    derivatives ``A x + B u`` (error of order ``(|lambda| dt)^4``, not the ``(|lambda| dt)^2`` of a
    straight line, so a switch keeps the energy of the piece it ends); the event's zero on it is
    found by regula falsi from the straight-line estimate ``frac``."""
    f0, f1 = sys.A @ x0 + sys.B @ u, sys.A @ x1 + sys.B @ u
    yu = sys.D @ u

    def state(th):
        h00, h10 = 2 * th ** 3 - 3 * th ** 2 + 1, th ** 3 - 2 * th ** 2 + th
        h01, h11 = -2 * th ** 3 + 3 * th ** 2, th ** 3 - th ** 2
        return h00 * x0 + h10 * dt * f0 + h01 * x1 + h11 * dt * f1

    lo, hi, g_lo, g_hi = 0.0, 1.0, float(g0), float(g1)
    th = frac
    for _ in range(EVENT_REFINE_STEPS):
        if not g_lo > g_hi:
            break
        x = state(th)
        gv = float(fn(x[:, None], (sys.C @ x + yu)[:, None])[0])
        if gv > 0.0:
            lo, g_lo = th, gv
        else:
            hi, g_hi = th, gv
        if g_lo > g_hi:
            th = lo + g_lo / (g_lo - g_hi) * (hi - lo)
    return th, state(th)


class _BackOnStop:
    """Event value for the arm's return to its outer stop: armed once the arm has moved ``q_min``.

    Right after the arm leaves the stop its compression may dip by rounding below zero; that
    is not a return."""

    def __init__(self, q_min: float, q_back: float = 0.0):
        self.q_min = max(q_min, 2.0 * q_back)
        self.q_back = q_back  # without a preload the return is asymptotic: this close counts
        self.armed = False

    def __call__(self, xs, ys):
        q = xs[0] - xs[2]
        moved = self.armed | (np.maximum.accumulate(q) > self.q_min)
        self.armed = bool(moved[-1])
        return np.where(moved, q - self.q_back, 1.0)


def _member(group, ix: int, iv: int, inside: bool):
    """Event value of one cage group's membership, in metres: ``min(x_a - gap, F / k)``.

    ``F / k = (x_a - gap) + (c / k) x_a'`` is the group's force over its stiffness: the
    deflection its force stands for. Positive while the group pushes; an engaged group
    (``inside``) leaves when it falls to zero (it would pull), a disengaged one touches (or
    pushes again) when it rises above zero."""
    g, kj, cj = group
    tau = cj / kj

    def fn(xs, ys):
        pen = xs[ix] - g
        m = np.minimum(pen, pen + tau * xs[iv])
        return m if inside else -m
    return fn


def _never(xs, ys):
    return np.ones(xs.shape[1])


def impact_response(chain: ImpactChain, speed_m_s: float, max_time_s: float = MAX_TIME_S) -> ImpactResponse:
    """Run the piecewise-linear impact of the chain hitting the obstacle at ``speed_m_s``.

    The pieces are the absorber's (``held``, sliding) times the set of engaged cage groups
    (:attr:`ImpactChain.cage_groups`): a group joins when the cage's deflection passes its
    gap and leaves when its own force ``k_i (x_a - gap_i) + c_i x_a'`` falls to zero (it
    cannot pull); each set is one LTI piece with the constant input ``F_gap = sum k_i gap_i``.
    The sliding piece with no group engaged is ``free``.

    Parameters
    ----------
    chain : ImpactChain
    speed_m_s : approach speed of the whole vehicle at first contact (> 0)
    max_time_s : run no further (the figures of what is not over by then are None)

    Returns
    -------
    ImpactResponse

    Examples
    --------
    >>> r = impact_response(ImpactChain(1.32, 0.098, 12000.0, 15.0, 4.0, 4400.0, 0.012), 2.58)
    >>> round(r.peak_compression_m * 1e3, 1) > 0
    True
    """
    mb, ma = chain.body_mass_kg, chain.sliding_mass_kg
    m = mb + ma
    k, f0, stroke = chain.stiffness_n_m, chain.preload_n, chain.stroke_m
    rf = chain.friction_ratio
    groups = chain.cage_groups
    systems: dict = {}

    def system(kind, engaged, sense=1):
        key = (kind, engaged, sense)
        if key not in systems:
            groups_on = sorted(engaged)
            sys = held_system(chain, groups_on) if kind == "held" else contact_system(chain, groups_on, sense)
            systems[key] = (sys, _grid_dt(sys), _engaged_sums(chain, groups_on))
        return systems[key]

    rec = {"t": [], "q": [], "v_b": [], "defl": [], "force": [], "decel": [], "v_com": []}

    def put(t, q, vb, defl, force, decel, vcom=None):
        rec["v_com"].append(vb if vcom is None else vcom)
        rec["t"].append(t)
        rec["q"].append(q)
        rec["v_b"].append(vb)
        rec["defl"].append(defl)
        rec["force"].append(force)
        rec["decel"].append(decel)

    hard_stop = False
    pieces: list[str] = []
    t = 0.0
    mode, q_hold, sense = "held", 0.0, 1
    engaged = frozenset(j for j, grp in enumerate(groups) if grp[0] <= 0.0)
    state = np.array([0.0, speed_m_s])  # held: [x_a, v]
    rebound = None
    progressive = len(groups) > 1
    deepest = 0.0
    for _ in range(MAX_SWITCHES):
        if engaged:
            deepest = max(deepest, max(groups[j][0] for j in engaged))
        at_rest, bottomed = q_hold <= 0.0, q_hold >= stroke
        if mode == "held":
            name = "held@" + ("rest" if at_rest else "stroke" if bottomed else "friction")
        else:
            name = "contact" if engaged else "free"
        pieces.append(f"{name}/{len(engaged)}" if progressive else name)
        if mode == "held":
            sys_l, dt, (kc, cc, fg) = system("held", engaged)
            u = np.array([0.0, fg])
            spring = f0 + k * q_hold

            def compress(xs, ys, spring=spring, kc=kc, cc=cc, fg=fg):  # > 0 while held against compression
                n = kc * xs[0] + cc * xs[1] - fg
                return spring + rf * n - n * mb / m

            def extend(xs, ys, spring=spring, kc=kc, cc=cc, fg=fg):  # > 0 while held against extension
                n = kc * xs[0] + cc * xs[1] - fg
                return n * mb / m - spring + rf * n

            fns = [_never if bottomed else compress, _never if at_rest else extend]
            fns += [_member(groups[j], 0, 1, j in engaged) for j in range(len(groups))]
            now = [float(f(state[:, None], None)[0]) for f in fns[:2]]
            if engaged and min(now) <= 0.0:
                te, xe, which = t, state, int(np.argmin(now))  # the push beats the hold at once
            else:
                force_of = (lambda ys: ys[0] * mb / m) if at_rest or bottomed else (
                    lambda ys, spring=spring: np.full(ys.shape[1], spring))
                te, xe, which = _run_piece(sys_l, state, u, dt, t, fns,
                                           lambda tt, xs, ys, q_hold=q_hold, force_of=force_of: put(
                                               tt, np.full(tt.shape, q_hold), xs[1], np.maximum(ys[0], 0.0),
                                               force_of(ys), ys[1]), max_time_s)
                if te is None:
                    break
            t = te
            if which in (0, 1):  # the arm starts to move: compressing (0) or extending (1)
                mode, sense = "sliding", 1 if which == 0 else -1
                state = np.array([xe[0] + q_hold, xe[1], xe[0], xe[1]])
                continue
            engaged = engaged ^ {which - 2}
            if not engaged:
                if at_rest:  # the cage leaves the obstacle with the arm at rest
                    rebound = -xe[1]
                    mode = "done"
                    break
                mode = "sliding"  # the cage lets go of an arm held in: it returns
                state = np.array([xe[0] + q_hold, xe[1], xe[0], xe[1]])
                continue
            state = xe
            continue
        rate = state[1] - state[3]
        if rate != 0.0:  # (0 exactly when the arm starts from held: the held piece gave the sense)
            sense = 1 if rate > 0.0 else -1
        sense_on = sense if (engaged and rf > 0.0) else 1
        sys, dt, (_, _, fg) = system("contact", engaged, sense_on)
        u = np.array([f0, fg])

        def q_of(xs):
            return xs[0] - xs[2]

        back = _BackOnStop(1e-9 * max(stroke, 1e-6), 0.0 if f0 > 0 else 1e-3 * RETURN_TOLERANCE * stroke)
        turn = (lambda xs, ys, s=sense_on: s * (xs[1] - xs[3])) if (engaged and rf > 0.0) else _never
        fns = [back, lambda xs, ys: stroke - q_of(xs), turn]  # back on the outer stop; on the hard stop; q' = 0
        fns += [_member(groups[j], 2, 3, j in engaged) for j in range(len(groups))]

        def record(tt, xs, ys):
            put(tt, ys[0], xs[1], np.maximum(ys[2], 0.0), ys[1], ys[3], (mb * xs[1] + ma * xs[3]) / m)

        te, xe, which = _run_piece(sys, state, u, dt, t, fns, record, max_time_s)
        if te is None:
            break
        t = te
        vcom = (mb * xe[1] + ma * xe[3]) / m
        if which == 1:
            hard_stop = True
            if engaged:
                mode, q_hold = "held", stroke
                state = np.array([xe[2], vcom])
            else:  # bottomed while free (not reachable from a push): lose the relative velocity
                state = np.array([xe[0], vcom, xe[2], vcom])
            continue
        if which == 0:
            if engaged:
                mode, q_hold = "held", 0.0
                state = np.array([xe[2], vcom])
                continue
            rebound = -vcom
            mode = "done"
            break
        if which == 2:  # q' = 0 against the wall's friction: held there, or turning (decided by the held piece)
            mode, q_hold = "held", float(xe[0] - xe[2])
            state = np.array([xe[2], vcom])
            continue
        engaged = engaged ^ {which - 3}
        state = xe
    tt = np.concatenate(rec["t"]) if rec["t"] else np.zeros(1)
    q = np.concatenate(rec["q"]) if rec["q"] else np.zeros(1)
    vb = np.concatenate(rec["v_b"]) if rec["v_b"] else np.full(1, speed_m_s)
    defl = np.concatenate(rec["defl"]) if rec["defl"] else np.zeros(1)
    force = np.concatenate(rec["force"]) if rec["force"] else np.zeros(1)
    decel = np.concatenate(rec["decel"]) if rec["decel"] else np.zeros(1)
    vc = np.concatenate(rec["v_com"]) if rec["v_com"] else np.full(1, speed_m_s)
    # The sample at the final switch closes the record.
    if mode == "done":
        tt, q = np.append(tt, t), np.append(q, 0.0)
        vb, defl = np.append(vb, -rebound), np.append(defl, 0.0)
        force, decel = np.append(force, 0.0), np.append(decel, 0.0)
        vc = np.append(vc, -rebound)
    stop = first_crossing(tt, vb, 0.0)
    touching = np.flatnonzero(defl > 0.0)
    contact_end = last_above(tt, defl, 0.0) if touching.size else 0.0
    ret = None
    if mode == "done":
        ret = last_above(tt, q, RETURN_TOLERANCE * stroke) if np.any(q > RETURN_TOLERANCE * stroke) else 0.0
    peak_q = float(q.max())
    return ImpactResponse(
        speed_m_s=speed_m_s, peak_compression_m=peak_q,
        peak_absorber_force_n=float(max(force.max(), f0)), peak_cage_force_n=float(defl.max()),
        peak_deceleration_m_s2=float(np.abs(decel).max()), full_stop_s=stop,
        contact_duration_s=contact_end if mode == "done" else None,
        rebound_speed_m_s=rebound, restitution=None if rebound is None else rebound / speed_m_s,
        return_time_s=ret, hard_stop_reached=hard_stop or peak_q >= stroke * (1 - 1e-9),
        t=tt, q=q, v_b=vb, deflection=defl, force=force, deceleration=decel, pieces=pieces,
        v_com=vc, com_full_stop_s=first_crossing(tt, vc, 0.0), deepest_engaged_gap_m=deepest)


def first_crossing(t, y, level=0.0):
    """First time ``y`` falls to ``level`` (linear interpolation), or None."""
    idx = np.flatnonzero(y <= level)
    if not idx.size:
        return None
    i = idx[0]
    if i == 0:
        return float(t[0])
    f = (y[i - 1] - level) / (y[i - 1] - y[i])
    return float(t[i - 1] + f * (t[i] - t[i - 1]))


def last_above(t, y, level):
    """Last time ``y`` is above ``level`` (linear interpolation to the next sample; ``y`` must pass
    ``level`` somewhere)."""
    idx = np.flatnonzero(y > level)
    i = idx[-1]
    if i + 1 >= len(t):
        return float(t[i])
    f = (y[i] - level) / (y[i] - y[i + 1]) if y[i] != y[i + 1] else 0.0
    return float(t[i] + f * (t[i + 1] - t[i]))


def msd_closed_form(mass_kg: float, stiffness_n_m: float, damping_n_s_m: float, speed_m_s: float) -> dict:
    """The ideal absorber against a rigid obstacle, in closed form.

    ``m x'' + c x' + k x = 0``, ``x(0) = 0``, ``x'(0) = v``; contact ends when the contact force
    ``k x + c x'`` returns to zero, i.e. when ``x'' = 0``, which is at twice the time of the peak
    in every case. With ``wn = sqrt(k/m)``, ``zeta = c / (2 sqrt(k m))``:

    * ``zeta < 1``: ``t_p = acos(zeta) / wd``, ``x_p = v/wn exp(-zeta/sqrt(1-zeta^2) atan(sqrt(1-zeta^2)/zeta))``,
      rebound ``e = exp(-zeta (pi - 2 asin zeta) / sqrt(1 - zeta^2))``;
    * ``zeta = 1``: ``t_p = 1/wn``, ``x_p = v / (e wn)``, ``e = exp(-2)``;
    * ``zeta > 1``: ``s1,2 = -wn (zeta -+ sqrt(zeta^2-1))``, ``t_p = ln(s2/s1)/(s1-s2)``,
      ``x(t) = v (e^{s1 t} - e^{s2 t}) / (s1 - s2)``, ``e = -x'(2 t_p) / v``.

    Returns ``{"peak_m", "peak_time_s", "contact_duration_s", "restitution"}``.
    """
    k, c, m, v = stiffness_n_m, damping_n_s_m, mass_kg, speed_m_s
    wn = math.sqrt(k / m)
    z = c / (2 * math.sqrt(k * m))
    if z < 1 - 1e-9:
        s = math.sqrt(1 - z * z)
        wd = wn * s
        tp = math.acos(z) / wd
        xp = v / wn * math.exp(-z / s * math.atan2(s, z))
        e = math.exp(-z * (math.pi - 2 * math.asin(z)) / s)
    elif z <= 1 + 1e-9:
        tp = 1 / wn
        xp = v / (math.e * wn)
        e = math.exp(-2.0)
    else:
        r = math.sqrt(z * z - 1)
        s1, s2 = -wn * (z - r), -wn * (z + r)
        tp = math.log(s2 / s1) / (s1 - s2)
        xp = v * (math.exp(s1 * tp) - math.exp(s2 * tp)) / (s1 - s2)
        ts = 2 * tp
        e = -(s1 * math.exp(s1 * ts) - s2 * math.exp(s2 * ts)) / (s1 - s2)
    return {"peak_m": xp, "peak_time_s": tp, "contact_duration_s": 2 * tp, "restitution": e}
