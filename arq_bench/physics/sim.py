"""The simulated robot in its world, run on the multi-rate schedule against flight software.

``Simulation`` is the step loop. At every physics step it runs the tasks the schedule says
are due, in the schedule's order, then steps the world:

* ``imu``        sample the IMU (acceleration from the change of velocity over its period);
                 PX4's estimators of ``[fidelity]`` (``gyro_attitude``, ``ekf_odometry``) take
                 every sample, the software only while it reads the IMU;
* ``hall``       sample the four Hall channels (200 Hz); the reading is queued and delivered
                 when its UART delay has passed;
* ``mocap``      sample motion capture; delivered after its latency (to PX4's local position
                 estimate with ``fidelity.ekf_odometry``, whose published estimate the software
                 gets instead);
* deliveries     readings whose arrival time has come go to the software, oldest first;
* ``setpoint``   the companion computer's tick (50 Hz: planner and geometric controller);
* ``inner_loop`` PX4's attitude and rate loop with the attitude estimate; it returns the four
                 normalized motor commands the world applies until the next tick (and the
                 world's rotor drag of ``fidelity.rotor_drag`` is set from the state read there).

The flight software is anything with the methods of :class:`FlightSoftware`; it is handed only
what the real robot's software gets. Noise comes from per-sensor streams seeded by the trial
seed, so the same seed gives the same run, bit for bit.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Sequence
from typing import Protocol

import numpy as np

from ..spec import PrototypeSpec
from .estimators import GyroAttitudeEstimate, LocalPositionEstimate
from .hall import HallChain, HallFault, HallReading
from .sensors import ARRIVAL_SLACK_S, AttitudeEstimate, Imu, ImuSample, Mocap, MocapSample
from .world import VehicleState, World


class FlightSoftware(Protocol):
    """What the step loop calls; the onboard stack's adapter implements it."""

    uses_imu: bool  # optional; False: the IMU is not sampled (read at each IMU slot: it may change)

    def on_imu(self, sample: ImuSample) -> None: ...

    def on_hall(self, reading: HallReading) -> None: ...

    def on_mocap(self, sample: MocapSample) -> None: ...

    def setpoint_tick(self, t: float) -> None: ...

    def inner_loop_tick(self, t: float, quaternion_wxyz, rates_body) -> Sequence[float]: ...


class Simulation:
    """A world, its sensors and a flight software, stepped on the schedule."""

    def __init__(self, world: World, software: FlightSoftware, seed: int = 0, noise: bool = True,
                 hall_faults: tuple[HallFault, ...] = ()):
        spec: PrototypeSpec = world.spec
        self.world = world
        self.software = software
        self.schedule = world.schedule
        self.hall = HallChain(spec, seed=seed, faults=hall_faults, noise=noise)
        self.mocap = Mocap(spec, seed=seed, noise=noise)
        self.imu = Imu(spec, seed=seed, noise=noise)
        fid = spec.fidelity
        self.attitude = (GyroAttitudeEstimate(spec, self.imu.gyro_bias, world.state().quaternion_wxyz)
                         if fid.gyro_attitude else AttitudeEstimate(spec, seed=seed, noise=noise))
        # The local position's stream starts at a phase of its own (the flight controller's clock
        # is not the collision's), drawn from the seed, noise or not.
        self.local_position = (LocalPositionEstimate(spec, self.imu.accel_bias,
                                                     float(np.random.default_rng([seed, *b"stream phase"]).random()))
                               if fid.ekf_odometry else None)
        self._estimators_read_imu = fid.gyro_attitude or fid.ekf_odometry
        self._drag = fid.rotor_drag
        self._hall_queue: collections.deque[HallReading] = collections.deque()
        self._mocap_queue = self.mocap.queue
        self._imu_prev_velocity: tuple[float, float, float] | None = None
        self._imu_period = self.schedule.periods["imu"]
        self._imu_dt = self.schedule.dt_s * self._imu_period
        self._imu_last = -1  # the step of the last IMU sample
        self.calls = collections.Counter()
        # Which tasks fall on each step of the schedule's cycle (its periods' least common
        # multiple): one lookup per step instead of a test per task. The IMU is sampled only while
        # the software reads it (the IMU detector; the Hall pipeline's fallback while a channel is
        # bad): PX4's own attitude estimate is modelled directly.
        p = self.schedule.periods
        periods = [p["imu"], p["hall"], p["mocap"], p["setpoint"], p["inner_loop"]]
        self._cycle = math.lcm(*periods)
        self._due = [tuple(n % q == 0 for q in periods) for n in range(self._cycle)]

    def _joint_compressions(self) -> list[float]:
        w = self.world
        if not w.arm_joints or w.free:  # (in free flight the arms are on their stops)
            return [0.0] * w.spec.arm_count
        return [s[0] for s in w.arms.peek()]  # the arm model reuses this read in the step

    def step(self) -> VehicleState | None:
        """One physics step with whatever tasks are due; returns the state if it was read."""
        w, sw = self.world, self.software
        n, t = w.steps, w.t
        state = None
        imu, hall, mocap, setpoint, inner = self._due[n % self._cycle]
        if imu and (self._estimators_read_imu or getattr(sw, "uses_imu", True)):
            state = w.state()
            v = state.velocity
            p = self._imu_prev_velocity
            self._imu_prev_velocity = v
            if p is None or self._imu_last == n - self._imu_period:  # (after a pause: only primes)
                p = p or v
                k = 1.0 / self._imu_dt
                accel = ((v[0] - p[0]) * k, (v[1] - p[1]) * k, (v[2] - p[2]) * k)
                sample = self.imu.sample(t, accel, state.rotation_rows, state.rates_body)
                if self._estimators_read_imu:
                    self._estimators_on_imu(sample, state)
                if getattr(sw, "uses_imu", True):
                    sw.on_imu(sample)
                self.calls["imu"] += 1
            self._imu_last = n
        if hall:
            reading = self.hall.sample(t, self._joint_compressions(), w.rotors.omega)
            if reading is not None:
                self._hall_queue.append(reading)
            self.calls["hall"] += 1
        if mocap:
            state = state or w.state()
            self.mocap.sample(t, state.position, state.velocity)
            self.calls["mocap"] += 1
        hq, t_arrived = self._hall_queue, t + ARRIVAL_SLACK_S
        while hq and hq[0].t_arrival_s <= t_arrived:
            sw.on_hall(hq.popleft())
        mq = self._mocap_queue
        lp = self.local_position
        if mq and mq[0].t_arrival_s <= t_arrived:
            if lp is None:
                sw.on_mocap(self.mocap.arrived(t))
            elif lp.started:
                lp.fuse(self.mocap.arrived(t))
        if lp is not None:
            box = lp.outbox
            if box and box[0].t_arrival_s <= t_arrived:
                sw.on_mocap(lp.arrived(t))
        if setpoint:
            sw.setpoint_tick(t)
            self.calls["setpoint"] += 1
        if inner:
            state = state or w.state()
            q, rates = self.attitude.estimate(state.quaternion_wxyz, state.rates_body)
            w.command(sw.inner_loop_tick(t, q, rates))
            if self._drag:
                w.set_rotor_drag(state)
            self.calls["inner_loop"] += 1
        w.step()
        return state

    def _estimators_on_imu(self, sample: ImuSample, state: VehicleState) -> None:
        """PX4's estimators take an IMU sample (the local position starts on the truth at its first)."""
        att, lp = self.attitude, self.local_position
        if isinstance(att, GyroAttitudeEstimate):
            att.on_imu(sample, state.quaternion_wxyz)
        if lp is not None:
            if lp.started:
                lp.on_imu(sample, state.rotation_rows)
            else:
                lp.start(sample.t_s, state.position, state.velocity)

    def run(self, duration_s: float, on_step=None) -> None:
        """Run for ``duration_s``; ``on_step(sim, state_or_None)`` is called after every step."""
        steps = int(round(duration_s / self.schedule.dt_s))
        for _ in range(steps):
            state = self.step()
            if on_step is not None:
                on_step(self, state)
