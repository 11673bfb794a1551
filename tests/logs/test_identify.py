"""Identification from a log (arq_bench/logs/identify.py, ``arq-bench calibrate --log``).

Against references the identification does not compute itself: the numbers of the spec that flew a
bench trial (exported as a ULog and read back, as a robot's log), that trial's own summary (the
probes read the true state), PX4's own hover thrust estimate and the real log's spectrum, and a
synthetic signal of known noise densities.
"""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
from logdata import PX4_LOGS
from scipy.signal import welch

from arq_bench.cli import main
from arq_bench.logs.events import find_events
from arq_bench.logs.export import write_ulog
from arq_bench.logs.identify import (
    TOLERANCE_SIGMAS,
    allan_noise,
    calibrate,
    identify_imu_rest,
    rest_window,
    spec_values,
)
from arq_bench.logs.mapping import resolve
from arq_bench.logs.read import read_log
from arq_bench.model.assembly import vehicle_mass_properties
from arq_bench.rigs.record import Recorder
from arq_bench.rigs.scenario import load_scenario
from arq_bench.rigs.trial import run_trial
from arq_bench.spec import load_spec
from arq_bench.uncertainty import uncertain_numbers

KNOWN = {"springs.stiffness_n_m": 16000.0, "springs.damping_n_s_m": 25.0, "fidelity.motor_electrical": False}
"""The spec that flies the trials: an absorber other than the default spec's (12000 N/m, 15 N s/m), which
the identification starts from, and the first-order motors (their thrust is the linear model's, u T_cap,
as the identification takes it; the electric motors' bus sags less below the cap and make more)."""


@pytest.fixture(scope="module")
def known():
    return load_spec(None, KNOWN)


def _flown(tmp_path_factory, known, scenario: str, duration_s: float):
    result = run_trial(load_scenario(scenario, {"trials.duration_s": duration_s}), seed=7, spec=known,
                       recorder=Recorder())
    path = tmp_path_factory.mktemp("identify") / f"{scenario}.ulg"
    write_ulog(result.recording, path)
    return path, result.summary


@pytest.fixture(scope="module")
def wall(tmp_path_factory, known):
    """The one-arm wall trial of the known spec (6 s: the collision at 1.6 s, the hover again from 3.7 s),
    as a ULog, its summary, and the collision's calibration with the DEFAULT spec (the absorber's fit
    starting from that spec's)."""
    path, summary = _flown(tmp_path_factory, known, "wall_one_arm", 6.0)
    (cal,) = calibrate(read_log(path), load_spec(), event=1)
    return path, summary, cal


def _within(n, truth, sigmas=TOLERANCE_SIGMAS):
    """The truth lies within the tolerance --write would write (TOLERANCE_SIGMAS of the fit's uncertainty)."""
    return abs(n.value - truth) <= sigmas * n.uncertainty


def test_calibrate_recovers_the_absorber_of_the_spec_that_flew_the_log(wall):
    _, _, cal = wall
    k, c = cal.get("stiffness_n_m"), cal.get("damping_n_s_m")
    assert k.field == "springs.stiffness_n_m" and c.field == "springs.damping_n_s_m"
    assert _within(k, KNOWN["springs.stiffness_n_m"]), (k.value, k.uncertainty)
    assert _within(c, KNOWN["springs.damping_n_s_m"]), (c.value, c.uncertainty)
    # and the uncertainty says something: far narrower than the start's distance from the truth
    assert k.uncertainty < 0.05 * k.value and c.uncertainty < 0.3 * c.value
    assert abs(k.value - 12000.0) > 5 * k.uncertainty


def test_the_collision_figures_are_the_trials_own(wall):
    _, summary, cal = wall
    stop = cal.get("stop_s")
    assert abs(stop.value - summary.full_stop_after_contact_s) <= max(2 * stop.uncertainty, 1e-3)
    assert cal.get("intensity").value == pytest.approx(summary.intensity, abs=0.01)
    assert cal.get("direction_deg").value == pytest.approx(summary.direction_deg, abs=1.0)
    assert cal.get("peak_deceleration_m_s2").value == pytest.approx(summary.peak_deceleration_m_s2, rel=0.02)
    assert cal.t_s == pytest.approx(summary.contact_time_s, abs=0.002)  # the Hall's own delay: 1 ms on the UART
    assert any("not calibrated here" in n for n in cal.notes)


def test_hover_recovers_the_thrust_and_the_mass_of_the_spec(wall, known):
    path, summary, _ = wall
    (hover,) = [c for c in calibrate(read_log(path), known) if c.kind == "hover"]
    assert hover.t_s > summary.contact_time_s + 1.0  # the hover again after the recovery
    thrust, mass = hover.get("max_thrust_n"), hover.get("mass_kg")
    assert thrust.field == "rotors.max_thrust_n"
    assert _within(thrust, known.rotor_design.max_thrust_n), (thrust.value, thrust.uncertainty)
    assert _within(mass, vehicle_mass_properties(known).mass), (mass.value, mass.uncertainty)
    assert thrust.uncertainty < 0.01 * thrust.value
    # against a spec whose motors are electric, the linear model's thrust is not the spec's: reported only
    (electric,) = [c for c in calibrate(read_log(path), load_spec()) if c.kind == "hover"]
    assert electric.get("max_thrust_n").field is None and any("electric" in n for n in electric.notes)


def test_a_hover_leaning_on_something_is_reported_never_written(tmp_path_factory, known):
    # hit by the board, the known spec's robot recovers against it and holds its place tilted ~5 deg
    path, summary = _flown(tmp_path_factory, known, "passive_hit", 4.0)
    assert summary.in_contact_at_end
    leaning = [c for c in calibrate(read_log(path), known) if c.kind == "hover" and c.t_s > 1.0]
    assert leaning and all(c.get("max_thrust_n").field is None for c in leaning)
    assert any("tilted" in n and "never written" in n for c in leaning for n in c.notes)


def test_allan_deviation_recovers_known_white_noise_and_random_walk():
    rate, seconds = 100.0, 1800.0
    n_density, k_walk = 0.02, 0.002  # units/sqrt(Hz), units sqrt(Hz)
    rng = np.random.default_rng(3)
    n = int(rate * seconds)
    white = rng.normal(0.0, n_density * math.sqrt(rate), n)
    walk = np.cumsum(rng.normal(0.0, k_walk / math.sqrt(rate), n))
    a = allan_noise(white + walk, rate)
    assert a["noise_density"] == pytest.approx(n_density, rel=0.05)
    assert abs(a["noise_density"] - n_density) <= 3 * a["noise_density_se"]
    assert a["random_walk"] == pytest.approx(k_walk, rel=0.3)
    # white noise and a random walk: the floor is sqrt(2 N K / sqrt(3)) at tau = sqrt(3) N / K
    floor = math.sqrt(2 * n_density * k_walk / math.sqrt(3.0))
    assert a["bias_instability"] * 0.664 == pytest.approx(floor, rel=0.15)
    assert a["bias_instability_tau_s"] == pytest.approx(math.sqrt(3.0) * n_density / k_walk, rel=1.0)


def test_the_real_logs_imu_noise_before_arming_is_its_spectrums(px4_events):
    log = read_log(PX4_LOGS / "sample_px4_events.ulg")
    ch = resolve(log)
    events = find_events(log)
    arm = next(e for e in events if e.kind == "arm")
    lo, hi, what = rest_window(ch, events, arm)
    assert what == "before arming" and hi < arm.t_s
    cal = identify_imu_rest(ch, lo, hi, what, load_spec())
    imu = ch["imu"]
    sel = (imu.t >= lo) & (imu.t <= hi)
    for quantity in ("accel", "gyro"):
        for axis, name in enumerate("xyz"):
            x = imu.values[quantity][sel, axis]
            f, p = welch(x - x.mean(), fs=250.0, nperseg=1024)
            reference = math.sqrt(np.median(p[(f >= 0.5) & (f <= 5.0)]) / 2.0)  # one-sided PSD = 2 N^2
            got = cal.get(f"{quantity}_noise_density_{name}").value
            assert got == pytest.approx(reference, rel=0.2), (quantity, name)


def test_the_real_logs_hover_agrees_with_px4s_hover_thrust_estimate():
    log = read_log(PX4_LOGS / "sample_px4_events.ulg")
    (cal,) = [c for c in calibrate(log, load_spec()) if c.kind == "hover"]
    px4, ours = cal.checks["px4_hover_thrust_estimate"], cal.get("hover_throttle")
    assert ours.value == pytest.approx(px4, rel=0.005)
    assert abs(ours.value - px4) <= 3 * ours.uncertainty
    assert px4 == pytest.approx(0.491, abs=0.001)  # what the log's hover_thrust_estimate says over 21.7-22.6 s


def test_a_drops_height_and_bounce_are_the_trials(tmp_path_factory):
    result = run_trial(load_scenario("drop"), seed=7, recorder=Recorder())
    path = tmp_path_factory.mktemp("drop") / "drop.ulg"
    write_ulog(result.recording, path)
    log = read_log(path)
    (drop,) = [c for c in calibrate(log, load_spec()) if c.kind == "drop"]
    assert drop.get("drop_height_m").value == pytest.approx(1.8, rel=0.01)  # the scenario's drop_height_m
    # The bench's robot lands on a cage and rebounds on its arm without leaving the floor (its centre of
    # mass rises 8 mm): the IMU never reads it in the air again, and the true centre of mass never falls
    # freely after the impact (its downward acceleration over any 10 ms stays below 0.9 g).
    assert any(n.startswith("no bounce") for n in drop.notes)
    assert "bounce_height_m" not in {n.key for n in drop.numbers}
    truth = log.topic("vehicle_local_position_groundtruth")  # the centre of mass, NED, 500 Hz
    t, vz = truth.t, -truth.fields["vz"]
    after = (t > drop.end_s + 0.03) & (t < drop.end_s + 1.5)
    k = 5  # 10 ms at 500 Hz
    acc = (vz[after][k:] - vz[after][:-k]) / (t[after][k:] - t[after][:-k])
    assert acc.min() > -0.9 * 9.80665


# -- --write ----------------------------------------------------------------------------------------


def test_write_changes_exactly_the_identified_fields(wall, tmp_path, capsys):
    path, _, cal = wall
    spec_file = tmp_path / "mine.toml"
    shutil.copy(load_spec().source_path, spec_file)
    before = spec_file.read_text().splitlines()
    assert main(["calibrate", "--log", str(path), "--event", "1", "--spec", str(spec_file), "--write"]) == 0
    out = capsys.readouterr().out
    after = spec_file.read_text().splitlines()
    changed = [(a, b) for a, b in zip(before, after) if a != b]
    assert len(before) == len(after)
    assert sorted(b.split("=")[0].strip() for _, b in changed) == ["damping_n_s_m", "preload_n", "stiffness_n_m"]
    assert all(b.lstrip().startswith(("stiffness_n_m", "damping_n_s_m", "preload_n")) for _, b in changed)
    spec = load_spec(spec_file)
    k = cal.get("stiffness_n_m")
    assert spec.springs.stiffness_n_m == pytest.approx(k.value, rel=1e-5)
    prov = spec.provenance["springs.stiffness_n_m"]
    assert prov.source == "calibrated" and path.name in prov.note and "event 1" in prov.note
    assert "rms residual" in prov.note
    tol = next(u.tolerance for u in uncertain_numbers(spec) if u.field == "springs.stiffness_n_m")
    assert tol.relative == pytest.approx(TOLERANCE_SIGMAS * k.uncertainty / k.value, rel=0.05)
    assert tol.relative < 0.10  # narrower than a calibrated number's default: --uncertain draws what was measured
    assert "wrote 3 numbers" in out


def test_only_spec_fields_are_written(wall):
    _, _, cal = wall
    assert set(spec_values([cal])) == {"springs.stiffness_n_m", "springs.damping_n_s_m", "springs.preload_n"}


# -- bad input --------------------------------------------------------------------------------------


def _refused(capsys, argv) -> str:
    assert main(argv) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("note: ")]
    assert len(err) == 1 and err[0].startswith("error: ")
    err = err[0]
    return err


def test_an_event_the_log_does_not_have_is_refused(capsys):
    err = _refused(capsys, ["calibrate", "--log", str(PX4_LOGS / "sample_px4_events.ulg"), "--event", "9"])
    assert "--event 9" in err and "4 events" in err


def test_an_event_that_identifies_nothing_is_refused(capsys):
    # event 3 of the SITL flight: a landing after a descent, no free fall before it
    err = _refused(capsys, ["calibrate", "--log", str(PX4_LOGS / "sample_px4_events.ulg"), "--event", "3"])
    assert "event 3 (landing" in err and "identifies nothing" in err
    # event 4: the disarm, 1 s before the log ends: no rest window after it
    err = _refused(capsys, ["calibrate", "--log", str(PX4_LOGS / "sample_px4_events.ulg"), "--event", "4"])
    assert "event 4 (disarm" in err and "at rest" in err


def test_a_log_with_no_usable_channel_is_refused(tmp_path, capsys):
    csv = tmp_path / "temps.csv"
    csv.write_text("time,temperature\n" + "".join(f"{i * 0.01:.2f},{20 + i * 0.001:.3f}\n" for i in range(500)))
    err = _refused(capsys, ["calibrate", "--log", str(csv)])
    assert "nothing to identify" in err


def test_write_into_the_packaged_spec_is_refused_before_anything_runs(wall, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no workspace here: the packaged paper ARQ
    path, _, _ = wall
    err = _refused(capsys, ["calibrate", "--log", str(path), "--write"])
    assert "read-only" in err


def test_identify_flies_nothing():
    """No PyBullet (and no trial) behind a calibration: it runs where the robot's logs are."""
    import subprocess
    import sys

    code = ("import sys; from arq_bench.logs.identify import calibrate; from arq_bench.logs.read import read_log; "
            "from arq_bench.spec import load_spec; "
            f"calibrate(read_log({str(PX4_LOGS / 'sample_px4_events.ulg')!r}), load_spec()); "
            "print('pybullet' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
