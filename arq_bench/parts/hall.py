"""The Hall chain of one arm as a designed part: what its magnet, gap, stroke, sensor and ADC can tell apart.

The chain (one home for its arithmetic; :mod:`arq_bench.physics.hall` samples it per step from
the constants computed here):

* gap: the magnet rides on the sliding adapter, the sensor on the bolt barrel; at full length
  the gap is ``hall_gap_at_full_stroke + stroke``, at full compression ``hall_gap_at_full_stroke``
  (``gap = gap_min + stroke - q``);
* field on the axis of an axially magnetised disc (remanence Br, radius R, thickness L) at a
  distance z from its face: ``B(z) = Br/2 [(z+L)/sqrt(R^2+(z+L)^2) - z/sqrt(R^2+z^2)]``, and its
  slope ``dB/dz = Br/2 [R^2/(R^2+(z+L)^2)^1.5 - R^2/(R^2+z^2)^1.5]`` (negative: the field falls
  with the gap);
* A1302 (datasheet): ratiometric, quiescent output ``quiescent_fraction x Vcc``, sensitivity and
  output swing stated at 5 V and scaling with Vcc, noise ``noise_rms_v``; the motors add a ripple
  of ``motor_interference_fraction x (motor speed / maximum)`` of the output;
* ADC: ``2^bits`` levels over ``adc_reference_v``, ``counts = floor(V / Vref x 2^bits)``.

:class:`HallCalibration` (the counts -> d lookup of a bench sweep, :func:`calibration_table`) is the
table the robot's software uses. :func:`hall_figures` computes what a design review asks of the
chain: the counts at rest and at full stroke (and whether either saturates the sensor or the
ADC), the counts per mm over the travel, the noise and the ripple in counts and in d, the
reading at rest after the tare, the margin to the detector's threshold, and the compression a
push needs to read above it. :meth:`HallFigures.problem` says, in one line, why a chain cannot
be flown.

What the tare (:mod:`arq_bench.onboard.tare`) removes and what it cannot: the onboard stack
zeroes each channel on the middle of the range of its counts in the hover before the mission,
rounded to a whole count. That removes any constant offset (the A1302's quiescent spread, +-4 %;
the field at rest times a sensitivity that differs from the bench's, +-23 %; a supply or
reference drift), in whole counts. It cannot remove what changes from sample to sample (the
motors' ripple, the noise), the count's step over the stroke (a weak field near rest moves one
count per several millimetres), a saturated output, nor a drift of the output after the bench
calibration by a fraction of a count (the sensor's quiescent output drifts with temperature and
supply: the rest then sits anywhere within its count, read through the calibration's staircase
as it was measured).

The rest reading is therefore judged after the tare, at the peak of the ripple at the fastest
the motors turn in flight (the flight controller's PWM cap: thrust goes with the square of the
speed, so ``sqrt(rotors.pwm_cap_fraction)`` of the top speed; the run-up and the cruise are
flown above hover) and :data:`NOISE_SIGMAS` of noise, on one channel, over every position of its
rest within its count (:data:`REST_POSITIONS`, through the calibration measured before the
drift), and it must be below the detector's threshold: a single channel at its worst must not
start a detection by itself. Each term is already taken at its bound (the ripple's peak, 5
sigma, the worst position), so no further factor is asked. The rule is on one channel because a
rule on two neighbours at once would refuse the paper ARQ itself, and the robots drawn within
its tolerances, whose rests sit anywhere within their counts.

Reported, not refused: the arms together (``rest_intensity_nominal``, ``rest_intensity_worst``:
``arm_factor`` x the one-arm figure, two neighbours of an X, whose ripples are in phase when
their motors turn alike). The paper ARQ's own chain reads 2 counts above its zero on each arm at
the cap's ripple peak, d 0.075, C_B 0.106 on two neighbours: at the cap, a residual risk of the
paper's own design (in hover, 1.2 counts of ripple, it reads one count, d 0.0375, C_B 0.053). And
the ripple at the motors' top speed (beyond the cap the flight controller keeps to: d 0.11 on one
arm for the paper ARQ).

Saturation: an output at a rail or at the ADC's reference at rest is refused (the chain reads the
rail, not the arm); one that reaches it only towards full stroke is reported
(``saturated_from_m``) and refused only when it does so before the compression that reads above
the threshold: the bench calibration is taken through the same clipped output, so the last of
the stroke reads d = 1 early; detection and direction are unharmed and only the intensity of the
hardest hits is capped (the paper ARQ's A1302 at the high end of its sensitivity, +23 %, reaches
its rail in the last 0.1 mm, 0.2 mm with every other number of the chain at its end too).
"""

from __future__ import annotations

import bisect
import functools
import itertools
import math
from dataclasses import asdict, dataclass, replace

NOISE_SIGMAS = 5.0
"""The noise is taken at 5 sigma: a sample beyond it comes once in 3.5 million, about once in
70 minutes of four channels at 200 Hz (a single sample above the threshold starts a detection)."""
REST_POSITIONS = 20
"""Positions of the rest reading within its count swept for the worst case (0, 1/20, ... 19/20)."""
RIPPLE_PHASES = 64
"""Phases of the motor ripple a tare window sees (the ripple's phase advances by the motor speed x
5 ms per sample: a hover window of tenths of a second sees its peak and its trough)."""
CALIBRATION_POINTS = 400
"""Points of the bench sweep through the stroke (:func:`calibration_table`)."""


def disc_magnet_field_t(distance_m: float, remanence_t: float, radius_m: float, thickness_m: float) -> float:
    """On-axis flux density (T) of an axially magnetised disc at ``distance_m`` from its face.

    ``B = Br/2 [(z+L)/sqrt(R^2+(z+L)^2) - z/sqrt(R^2+z^2)]``.
    """
    z, r, length = distance_m, radius_m, thickness_m
    return remanence_t / 2 * ((z + length) / math.sqrt(r * r + (z + length) ** 2) - z / math.sqrt(r * r + z * z))


def disc_magnet_gradient_t_per_m(distance_m: float, remanence_t: float, radius_m: float, thickness_m: float) -> float:
    """dB/dz (T/m) of :func:`disc_magnet_field_t`: ``Br/2 [R^2/(R^2+(z+L)^2)^1.5 - R^2/(R^2+z^2)^1.5]``."""
    z, r2, length = distance_m, radius_m * radius_m, thickness_m
    return remanence_t / 2 * (r2 / (r2 + (z + length) ** 2) ** 1.5 - r2 / (r2 + z * z) ** 1.5)


@dataclass(frozen=True)
class HallChainDesign:
    """One arm's chain, from the spec's numbers (SI units; the sensor's figures as stated at 5 V)."""

    magnet_remanence_t: float
    magnet_radius_m: float
    magnet_thickness_m: float
    gap_at_full_stroke_m: float
    stroke_m: float
    supply_v: float
    quiescent_fraction: float
    sensitivity_v_per_t: float
    output_min_v: float
    output_max_v: float
    noise_rms_v: float
    motor_interference_fraction: float
    adc_bits: int
    adc_reference_v: float
    rate_hz: float

    @classmethod
    def of_spec(cls, spec, stroke_m: float | None = None) -> HallChainDesign:
        """The chain of a prototype spec (``stroke_m``: another stroke, as ``springs size --stroke`` asks)."""
        h, g, d = spec.hall, spec.geometry, spec.dimensions
        return cls(h.magnet_remanence_t, d.magnet_radius_m, d.magnet_thickness_m, g.hall_gap_at_full_stroke_m,
                   g.stroke_m if stroke_m is None else float(stroke_m), h.supply_v, h.quiescent_fraction,
                   h.sensitivity_v_per_t, h.output_min_v, h.output_max_v, h.noise_rms_v,
                   h.motor_interference_fraction, int(h.adc_bits), h.adc_reference_v, h.rate_hz)

    # -- the sensor at its supply (ratiometric: the datasheet's figures are at 5 V) ---------------
    @property
    def ratiometric_scale(self) -> float:
        return self.supply_v / 5.0

    @property
    def quiescent_v(self) -> float:
        return self.quiescent_fraction * self.supply_v

    @property
    def sensitivity_at_supply_v_per_t(self) -> float:
        return self.sensitivity_v_per_t * self.ratiometric_scale

    @property
    def swing_v(self) -> tuple[float, float]:
        """The sensor's output range at its supply (V)."""
        return self.output_min_v * self.ratiometric_scale, self.output_max_v * self.ratiometric_scale

    @property
    def levels(self) -> int:
        return 2 ** self.adc_bits

    @property
    def volts_per_count(self) -> float:
        return self.adc_reference_v / self.levels

    # -- compression -> gap -> field -> volts -> counts --------------------------------------------
    def gap_m(self, compression_m: float) -> float:
        return self.gap_at_full_stroke_m + self.stroke_m - compression_m

    def field_t(self, compression_m: float) -> float:
        return disc_magnet_field_t(self.gap_m(compression_m), self.magnet_remanence_t, self.magnet_radius_m,
                                   self.magnet_thickness_m)

    def raw_volts(self, compression_m: float) -> float:
        """The output the field asks for, before the sensor's swing clips it (V)."""
        return self.quiescent_v + self.sensitivity_at_supply_v_per_t * self.field_t(compression_m)

    def raw_volts_sweep(self, points: int):
        """(compression, :meth:`raw_volts`) at ``stroke_m * i / points`` for i = 0 ... points, in
        order (a generator: a scan may stop early): the bench sweep the design checks scan, the same
        numbers as :meth:`raw_volts` point by point, with the chain's constants read once."""
        stroke, base = self.stroke_m, self.gap_at_full_stroke_m + self.stroke_m
        magnet = self.magnet_remanence_t, self.magnet_radius_m, self.magnet_thickness_m
        v0, k = self.quiescent_v, self.sensitivity_at_supply_v_per_t
        for i in range(points + 1):
            q = stroke * i / points
            yield q, v0 + k * disc_magnet_field_t(base - q, *magnet)

    def volts(self, compression_m: float) -> float:
        """The sensor's noise-free output at a compression (V), clipped to its swing."""
        lo, hi = self.swing_v
        return min(max(self.raw_volts(compression_m), lo), hi)

    def counts_of_volts(self, volts: float) -> int:
        """The ADC's count for a voltage: ``floor(V / Vref x 2^bits)`` within ``[0, 2^bits - 1]``."""
        return min(self.levels - 1, max(0, int(volts / self.volts_per_count)))

    def counts_at(self, compression_m: float) -> int:
        """The noise-free, ripple-free count at a compression."""
        return self.counts_of_volts(self.volts(compression_m))

    def exact_counts(self, compression_m: float) -> float:
        """The unquantised, unclipped count: ``raw_volts / volts_per_count``."""
        return self.raw_volts(compression_m) / self.volts_per_count

    def counts_per_mm(self, compression_m: float) -> float:
        """The slope of :meth:`exact_counts` in compression, counts per millimetre (closed form)."""
        dbdz = disc_magnet_gradient_t_per_m(self.gap_m(compression_m), self.magnet_remanence_t,
                                            self.magnet_radius_m, self.magnet_thickness_m)
        return -self.sensitivity_at_supply_v_per_t * dbdz / self.volts_per_count * 1e-3

    def ripple_counts(self, motor_fraction: float, compression_m: float = 0.0) -> float:
        """Peak amplitude of the motors' ripple (counts) at a motor speed (share of its maximum)."""
        return self.motor_interference_fraction * motor_fraction * self.volts(compression_m) / self.volts_per_count

    @property
    def noise_counts(self) -> float:
        """The noise, rms, in counts."""
        return self.noise_rms_v / self.volts_per_count


@dataclass(frozen=True)
class HallCalibration:
    """Counts -> d, from a bench sweep of the arm through its stroke.

    ``counts`` rise monotonically with ``d`` from the rest count (d = 0) to the full-stroke
    count (d = 1); in between the table is interpolated linearly. A reading outside the table is
    one no compression can make (noise, a fault): it is extended linearly over the table's span,
    d = (count - rest) / span below the rest count and 1 + (count - full) / span above the full
    one, so that a few counts of noise stay near 0 or 1 while a sensor at its output rail or a
    shorted line reads far outside [0, 1], where the detector refuses it (its range tolerance).
    """

    counts: tuple[float, ...]
    d: tuple[float, ...]

    @property
    def rest_count(self) -> float:
        return self.counts[0]

    def to_d(self, count: float) -> float:
        c = self.counts
        if count <= c[0]:
            return (count - c[0]) / (c[-1] - c[0])
        if count >= c[-1]:
            return 1.0 + (count - c[-1]) / (c[-1] - c[0])
        if count != count:  # NaN: not a reading
            return count
        k = bisect.bisect_right(c, count)
        f = (count - c[k - 1]) / (c[k] - c[k - 1])
        return self.d[k - 1] + f * (self.d[k] - self.d[k - 1])


def calibration_table(chain: HallChainDesign, points: int = CALIBRATION_POINTS, offset_counts: float = 0.0
                      ) -> HallCalibration | None:
    """The calibration a user would measure with a jig: the count at each compression.

    The table keeps, for each distinct count, the smallest compression that produces it (the
    ADC staircase), so that d is 0 until the first count above the rest reading.
    ``offset_counts`` shifts the sensor's output by that many counts (a sensor whose rest sits
    elsewhere within its count). None when the count does not change over the stroke.
    """
    stroke, per_count, lo, hi = chain.stroke_m, chain.volts_per_count, *chain.swing_v
    counts: list[float] = []
    ds: list[float] = []
    for q, raw in chain.raw_volts_sweep(points):
        v = raw + offset_counts * per_count
        c = chain.counts_of_volts(min(max(v, lo), hi))
        if not counts or c > counts[-1]:
            counts.append(float(c))
            ds.append(q / stroke)
    if len(counts) < 2:
        return None
    ds[-1] = 1.0
    return HallCalibration(tuple(counts), tuple(ds))


def arm_factor(arm_angles_deg) -> float:
    """The largest intensity C_B that arms each reading d = 1 can make together: the largest
    ``|sum of their unit vectors|`` over every set of arms (sqrt(2) for four arms 90 deg apart:
    two neighbours). A rest reading every channel can show at once is this much larger in C_B."""
    u = [(math.cos(math.radians(a)), math.sin(math.radians(a))) for a in arm_angles_deg]
    best = 0.0
    for n in range(1, len(u) + 1):
        for subset in itertools.combinations(u, n):
            best = max(best, math.hypot(sum(x for x, _ in subset), sum(y for _, y in subset)))
    return best


def tare_shift(zero_counts: float, bench_rest_count: float) -> int:
    """What the tare subtracts from a channel's counts (:mod:`arq_bench.onboard.tare`): its zero in the
    hover (the middle of the window's range of counts) less the bench calibration's rest count,
    rounded to a whole count (half a count up)."""
    return math.floor(zero_counts - bench_rest_count + 0.5)


def tare_shift_counts(rest_exact_counts: float, ripple_counts: float, bench_rest_count: float) -> int:
    """:func:`tare_shift` of a hover in which the rest reading is ``rest_exact_counts`` (unquantised)
    with a ripple of ``ripple_counts`` peak: the middle of the range of its counts over the ripple's phases."""
    levels = [math.floor(rest_exact_counts + ripple_counts * math.sin(2 * math.pi * (j + 0.5) / RIPPLE_PHASES))
              for j in range(RIPPLE_PHASES)]
    return tare_shift(0.5 * (max(levels) + min(levels)), bench_rest_count)


def rest_reading_d(chain: HallChainDesign, calibration: HallCalibration, motor_fraction: float,
                   offset_counts: float = 0.0) -> tuple[float, float]:
    """The largest tared reading of an arm at rest, as (counts above the tared zero, d).

    The sensor's output shifted by ``offset_counts`` since ``calibration`` was measured; the ripple
    at ``motor_fraction`` at its peak plus :data:`NOISE_SIGMAS` of noise; the tare
    (:func:`tare_shift_counts`) taken in a hover whose ripple is any of 0, 1/4, ... 4/4 of that one
    (the hover's motor speed is the robot's: its mass is not the chain's to know), the worst."""
    x = chain.exact_counts(0.0) + offset_counts
    ripple = chain.ripple_counts(motor_fraction)
    peak = min(chain.levels - 1, math.floor(x + ripple + NOISE_SIGMAS * chain.noise_counts))
    shift = min(tare_shift_counts(x, ripple * k / 4, calibration.rest_count) for k in range(5))
    tared = peak - shift
    return tared - calibration.rest_count, max(0.0, calibration.to_d(tared))


def threshold_compression_m(chain: HallChainDesign, calibration: HallCalibration, threshold: float,
                            points: int = 2000) -> float | None:
    """The smallest compression whose noise-free, tared reading (one arm) is above ``threshold``
    through ``calibration`` (m; None if none within the stroke). ``chain`` may be another sensor
    than the calibration's (a drawn one): its rest is then tared to the calibration's rest count."""
    shift = chain.counts_at(0.0) - calibration.rest_count
    lo, hi = chain.swing_v
    for q, v in chain.raw_volts_sweep(points):  # (counts_at(q) for each q, from one sweep)
        if calibration.to_d(chain.counts_of_volts(min(max(v, lo), hi)) - shift) > threshold:
            return q
    return None


def saturated_from_m(chain: HallChainDesign, points: int = 2000) -> float | None:
    """The smallest compression at which the output is at its swing's end or at the ADC's reference
    (m; None if it is nowhere in the stroke)."""
    lo, hi = chain.swing_v
    top = min(hi, chain.adc_reference_v)
    for q, v in chain.raw_volts_sweep(points):
        if v >= top or v <= lo:
            return q
    return None


_STRONGER = ("a larger magnet (dimensions.magnet_radius_m, magnet_thickness_m, hall.magnet_remanence_t), "
             "a smaller geometry.hall_gap_at_full_stroke_m or a shorter geometry.stroke_m")
"""What makes a chain read an arm's push better (the remedy its problems name)."""


def _saturation_problem(saturation: str) -> str:
    return (f"{saturation}: the chain reads the rail, not the arm; a weaker magnet, a larger "
            "geometry.hall_gap_at_full_stroke_m or a less sensitive sensor (hall.sensitivity_v_per_t)")


def _threshold_problem(threshold: float) -> str:
    return f"no compression within the stroke reads above detection.threshold {threshold:g}; {_STRONGER}"


@dataclass(frozen=True)
class HallFigures:
    """What a design review asks of one chain (:func:`hall_figures`)."""

    rest_volts: float
    full_volts: float
    rest_count: int
    full_count: int
    saturation: str
    """"" or why the output saturates where it must not (at rest, or before the threshold)."""
    saturated_from_m: float | None
    """The compression from which the output is at its rail or the ADC's reference (None: never)."""
    counts_per_mm_rest: float
    counts_per_mm_mid: float
    counts_per_mm_full: float
    counts_per_d_rest: float
    """Counts per unit d at rest: counts per mm at rest x the stroke in mm."""
    noise_counts: float
    """rms."""
    flight_motor_fraction: float
    """The fastest the motors turn in flight over their top speed (``sqrt(rotors.pwm_cap_fraction)``)."""
    ripple_flight_counts: float
    ripple_full_counts: float
    """Peak amplitude of the ripple at rest, motors at that speed and at their top speed."""
    noise_d: float
    ripple_flight_d: float
    ripple_full_d: float
    """Noise (at :data:`NOISE_SIGMAS`) and ripple as d near rest (counts / counts per unit d at rest)."""
    rest_d_nominal: float
    """The spec's own chain after the tare, the motors at the cap: its largest rest reading (one arm)."""
    rest_counts_worst: float
    rest_d_worst: float
    """The largest tared rest reading, the motors at the cap, over every position of the rest within its count
    (counts above the tared zero, and d, one arm)."""
    rest_d_full_speed: float
    """Likewise with the motors at their top speed (reported, not refused)."""
    arm_factor: float
    rest_intensity_nominal: float
    """``arm_factor x rest_d_nominal``: C_B of the spec's own chain with every arm at its rest peak."""
    rest_intensity_worst: float
    """``arm_factor x rest_d_worst``: C_B with every arm at its worst position (reported, not refused)."""
    threshold: float
    margin: float
    """``threshold - rest_d_worst`` (must be positive: module docstring)."""
    untared_rest_d: tuple[float, float]
    """The rest reading without a tare over the sensor's tolerance (quiescent and sensitivity at
    their ends) through the nominal bench calibration: what the tare removes."""
    threshold_compression_m: float | None
    threshold_compression_low_m: float | None
    """Compression that reads above the threshold (one arm, tared, noise-free): the nominal sensor,
    and the one at the low end of its sensitivity tolerance read through the nominal calibration."""
    sensitivity_tolerance: float
    quiescent_tolerance: float

    def as_dict(self) -> dict:
        return asdict(self)

    def problem(self, rest_margin: bool = True) -> str:
        """Why the chain cannot be flown, in one line ("" when it can).

        ``rest_margin`` False leaves out the rest reading's margin below the threshold (a robot as
        built, a draw of a design's tolerances: its rest reading is what it is, and its trial shows
        whether its detector fires at rest, a false detection); a chain that saturates, or that no
        compression takes above the threshold, is refused still (:func:`hall_fit_problem`)."""
        if self.saturation:
            return _saturation_problem(self.saturation)
        if rest_margin and self.margin <= 0:
            return (f"at rest, tared in hover, one arm reads d up to {self.rest_d_worst:.3f} "
                    f"({self.rest_counts_worst:.0f} counts above its zero with its rest anywhere within its count: "
                    f"the motors' ripple is {self.ripple_flight_counts:.2f} counts at the PWM cap's speed, the noise "
                    f"{NOISE_SIGMAS * self.noise_counts:.2f} at {NOISE_SIGMAS:g} sigma; d {self.rest_d_nominal:.3f} "
                    f"as specified), not below detection.threshold {self.threshold:g}: "
                    f"{self.counts_per_mm_rest:.2f} counts per mm at rest, one count is d "
                    f"{1 / self.counts_per_d_rest:.3f}; {_STRONGER}")
        return "" if self.threshold_compression_m is not None else _threshold_problem(self.threshold)


def _fit(chain: HallChainDesign, threshold: float):
    """What decides whether a chain can be flown at all: its bench calibration (None: the count does
    not change over the stroke), the compression from which it saturates, the one that reads above
    ``threshold``, and why it saturates where it must not ("" if it does not)."""
    lo, hi = chain.swing_v
    cal = calibration_table(chain)
    q_sat = saturated_from_m(chain)
    q_thr = None if cal is None else threshold_compression_m(chain, cal, threshold)
    saturation = ""
    if q_sat is not None and (q_sat == 0.0 or q_thr is None or q_sat <= q_thr):
        where = "at rest" if q_sat == 0.0 else f"from {q_sat * 1e3:.2f} mm of compression, before the threshold,"
        v = chain.raw_volts(q_sat)
        saturation = (f"{where} the sensor's output ({v:.2f} V) is at its swing's end ({lo:.2f}-{hi:.2f} V: "
                      f"hall.output_min_v, output_max_v at hall.supply_v) or the ADC's reference "
                      f"(hall.adc_reference_v, {chain.adc_reference_v:g} V)")
    if cal is None and not saturation:
        saturation = "the count does not change over the stroke"
    return cal, q_sat, q_thr, saturation


@functools.lru_cache(maxsize=256)
def hall_fit_problem(chain: HallChainDesign, threshold: float) -> str:
    """:meth:`HallFigures.problem` without the rest margin (``rest_margin=False``: a robot as built)
    of :func:`hall_figures`' figures, from only what it reads (the saturation and the compression
    that reads above the threshold), not the rest readings over the ripple's phases and the
    sensor's tolerance: the same line, a fraction of the work (a drawn robot's four arms each load
    a spec of their own)."""
    _, _, q_thr, saturation = _fit(chain, threshold)
    if saturation:
        return _saturation_problem(saturation)
    return "" if q_thr is not None else _threshold_problem(threshold)


@functools.lru_cache(maxsize=256)  # keyed by the chain's own numbers: a spec loaded again is not analysed again
def hall_figures(chain: HallChainDesign, arm_angles_deg, threshold: float, flight_motor_fraction: float,
                 sensitivity_tolerance: float = 0.0, quiescent_tolerance: float = 0.0) -> HallFigures:
    """The design figures of a chain (module docstring).

    Parameters
    ----------
    chain
        The arm's chain.
    arm_angles_deg
        The arms' angles (for :func:`arm_factor`).
    threshold
        ``detection.threshold``.
    flight_motor_fraction
        The fastest the motors turn in flight over their top speed (``sqrt(rotors.pwm_cap_fraction)``:
        thrust goes with the square of the speed).
    sensitivity_tolerance, quiescent_tolerance
        Relative half-widths of the sensor's sensitivity and quiescent output (the spec's
        tolerances, :mod:`arq_bench.spec.tolerance`).
    """
    stroke = chain.stroke_m
    cal, q_sat, q_thr, saturation = _fit(chain, threshold)
    cpmm = (chain.counts_per_mm(0.0), chain.counts_per_mm(stroke / 2), chain.counts_per_mm(stroke))
    per_d = cpmm[0] * stroke * 1e3  # counts per unit d at rest
    ripple_flight, ripple_full = chain.ripple_counts(flight_motor_fraction), chain.ripple_counts(1.0)
    factor = arm_factor(arm_angles_deg)
    if cal is None:
        nominal = worst = full = (math.inf, math.inf)
        untared = (math.inf, math.inf)
        q_low = None
    else:
        nominal = rest_reading_d(chain, cal, flight_motor_fraction)
        positions = [k / REST_POSITIONS for k in range(REST_POSITIONS)]
        worst = max((rest_reading_d(chain, cal, flight_motor_fraction, p) for p in positions), key=lambda r: r[1])
        full = max((rest_reading_d(chain, cal, 1.0, p) for p in positions), key=lambda r: r[1])
        corners = [replace(chain, sensitivity_v_per_t=chain.sensitivity_v_per_t * (1 + s),
                           quiescent_fraction=chain.quiescent_fraction * (1 + z))
                   for s in (-sensitivity_tolerance, sensitivity_tolerance)
                   for z in (-quiescent_tolerance, quiescent_tolerance)]
        rest_d = [cal.to_d(c.counts_at(0.0)) for c in corners]
        untared = (min(rest_d), max(rest_d))
        q_low = threshold_compression_m(replace(chain, sensitivity_v_per_t=chain.sensitivity_v_per_t
                                                * (1 - sensitivity_tolerance)), cal, threshold)
    return HallFigures(
        rest_volts=chain.volts(0.0), full_volts=chain.volts(stroke), rest_count=chain.counts_at(0.0),
        full_count=chain.counts_at(stroke), saturation=saturation, saturated_from_m=q_sat, counts_per_mm_rest=cpmm[0],
        counts_per_mm_mid=cpmm[1], counts_per_mm_full=cpmm[2], counts_per_d_rest=per_d, noise_counts=chain.noise_counts,
        flight_motor_fraction=flight_motor_fraction, ripple_flight_counts=ripple_flight, ripple_full_counts=ripple_full,
        noise_d=NOISE_SIGMAS * chain.noise_counts / per_d, ripple_flight_d=ripple_flight / per_d,
        ripple_full_d=ripple_full / per_d, rest_d_nominal=nominal[1], rest_counts_worst=worst[0],
        rest_d_worst=worst[1], rest_d_full_speed=full[1], arm_factor=factor,
        rest_intensity_nominal=factor * nominal[1], rest_intensity_worst=factor * worst[1], threshold=threshold,
        margin=threshold - worst[1],
        untared_rest_d=untared, threshold_compression_m=q_thr, threshold_compression_low_m=q_low,
        sensitivity_tolerance=sensitivity_tolerance, quiescent_tolerance=quiescent_tolerance)
