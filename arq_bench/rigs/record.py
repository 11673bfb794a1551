"""A trial's recording: its sensors at their own rates, for the logs it is exported as.

A recorded trial's ``series`` (:data:`arq_bench.rigs.trial.SERIES`) is sampled every 5 physics
steps for the report's figures. A log wants more: the IMU as the flight software got it, at the
IMU's rate; PX4's attitude estimate at the inner loop's rate; the local position estimate the
companion computer got, as it arrived; the motor commands of each inner-loop tick; each Hall
reading with its raw counts and the d the companion computer converted; the supervisor's mode
changes and the collision events. A :class:`Recorder` passed to
:func:`~arq_bench.rigs.trial.run_trial` (``recorder=``) collects them from what each step
brought (:class:`~arq_bench.physics.sim.StepResult`) and gives a :class:`Recording`
(``TrialResult.recording``); :mod:`arq_bench.logs.export` writes it as a PX4 ULog or a ROS 2 bag.

Recording reads, it never steers: the trial flies the same numbers with and without it (the
recorder reads no state the trial would not have read, draws no noise, calls no sensor).
Frames are the bench's: world x, y, z with z up (ENU), body x forward, y left, z up (FLU).
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Recorder", "Recording"]


@dataclass
class Recording:
    """What a :class:`Recorder` collected: rows of plain tuples, each stream at its own rate.

    Attributes
    ----------
    imu
        ``(t, fx, fy, fz, wx, wy, wz)``: each IMU sample as the software got it (specific force,
        m/s², reading +g up at rest; body rates, rad/s; body FLU).
    imu_period_s
        The IMU's sample period (s).
    truth
        ``(t, x, y, z, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz)``: the true state at each step it
        was read (m, m/s in the world frame; the body-to-world quaternion; body rates, rad/s).
    attitude
        ``(t, qw, qx, qy, qz, wx, wy, wz)``: PX4's attitude estimate given to the inner loop at
        each of its ticks.
    local_position
        ``(t, x, y, z, vx, vy, vz)``: the local position estimate (or motion capture) the
        companion computer got, at its arrival.
    motors
        ``(t, u1, ..., un)``: the normalized motor commands of each inner-loop tick (0 to 1, 1 = the
        PWM cap).
    hall
        ``(t_arrival, t_sample, counts, d, valid)``: each Hall reading delivered to the companion
        computer (its raw ADC counts, None where dropped; d per arm as converted; which channels
        arrived).
    arms
        ``(t, q1, ..., qn)``: each arm's true compression (m) at each Hall delivery.
    modes
        ``(t, mode)``: the supervisor's mode at the start and at each change.
    events
        ``(t_detect, t_peak, intensity, direction_rad, source)``: each collision event raised.
    arm_count
        The number of arms (Hall channels, motors).
    meta
        The trial's conditions and summary (set by the trial at its end).
    """

    imu: list = field(default_factory=list)
    imu_period_s: float = 0.0
    truth: list = field(default_factory=list)
    attitude: list = field(default_factory=list)
    local_position: list = field(default_factory=list)
    motors: list = field(default_factory=list)
    hall: list = field(default_factory=list)
    arms: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    events: list = field(default_factory=list)
    arm_count: int = 4
    meta: dict = field(default_factory=dict)

    @property
    def end_s(self) -> float:
        """The last time recorded (s)."""
        return max((rows[-1][0] for rows in (self.imu, self.truth, self.hall, self.motors) if rows), default=0.0)


class Recorder:
    """Collects a trial's :class:`Recording` (see the module docstring).

    The trial calls :meth:`attach` before its first step, :meth:`on_step` after every step with
    what the step brought, and :meth:`finish` at its end.
    """

    def __init__(self):
        self.recording = Recording()

    def attach(self, world, flight) -> None:
        """Before the first step: the world and the flight software whose readings are recorded."""
        self.world, self.flight = world, flight
        self._sup = flight.supervisor
        self._compliant = bool(world.arm_joints)
        self._zero = (0.0,) * world.spec.arm_count
        rec = self.recording
        rec.arm_count = world.spec.arm_count
        rec.imu_period_s = world.schedule.dt_s * world.schedule.periods["imu"]
        self._mode = self._sup.mode
        rec.modes.append((world.t, self._mode.value))
        self._attitude = flight.attitude_estimate
        self._odometry = flight.odometry_sample
        self._imu, self._truth, self._hall, self._arms = rec.imu, rec.truth, rec.hall, rec.arms

    def on_step(self, state, hall, imu, events) -> None:
        """After a step: its state read (or None), the last Hall reading delivered (or None), the
        IMU sample taken (or None) and the collision events raised."""
        if imu is not None:
            f, w = imu.specific_force, imu.rates
            self._imu.append((imu.t_s, f[0], f[1], f[2], w[0], w[1], w[2]))
        if hall is not None:
            flight = self.flight
            self._hall.append((hall.t_arrival_s, hall.t_sample_s, hall.counts, flight.last_d,
                               tuple(c is not None for c in hall.counts)))
            arms = self.world.arms.compression if self._compliant else self._zero
            self._arms.append((hall.t_arrival_s, *arms))
            self._mode_at(hall.t_arrival_s)
        if state is not None:
            p, v, q, w = state.position, state.velocity, state.quaternion_wxyz, state.rates_body
            self._truth.append((state.t_s, p[0], p[1], p[2], v[0], v[1], v[2], q[0], q[1], q[2], q[3],
                                w[0], w[1], w[2]))
            self._estimates(state.t_s)
            self._mode_at(state.t_s)
        for e in events:
            self.recording.events.append((e.t_detect, e.t_peak, e.intensity, e.direction_rad, e.source))

    def _estimates(self, t: float) -> None:
        """A new attitude estimate (an inner-loop tick: the motors' commands with it) or a new
        local position arrived since the last look."""
        flight, rec = self.flight, self.recording
        att = flight.attitude_estimate
        if att is not self._attitude:
            self._attitude = att
            q, w = att
            rec.attitude.append((t, q[0], q[1], q[2], q[3], w[0], w[1], w[2]))
            rec.motors.append((t, *flight.last_command))
        odo = flight.odometry_sample
        if odo is not self._odometry:
            self._odometry = odo
            p, v = odo.position, odo.velocity
            rec.local_position.append((odo.t_arrival_s, p[0], p[1], p[2], v[0], v[1], v[2]))

    def _mode_at(self, t: float) -> None:
        mode = self._sup.mode
        if mode is not self._mode:
            self._mode = mode
            self.recording.modes.append((t, mode.value))

    def finish(self, meta: dict) -> Recording:
        """At the trial's end: the recording, with the trial's ``meta`` (conditions, summary)."""
        self._estimates(self.world.t)
        self.recording.meta = meta
        return self.recording

