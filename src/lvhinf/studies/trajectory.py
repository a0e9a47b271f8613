"""A pitch program shaped to fly the vehicle at (near) zero angle of attack
through the high-q̄ region: the trajectory side of load relief.

Why. The paper's program (:data:`~lvhinf.vehicle.pitch_program.DEFAULT_PROGRAM`)
turns the vehicle faster than gravity turns its velocity, so on Eq. 11 the
nominal vehicle, with no wind at all, flies at up to 4.7° of α near 31 s and
needs 7.4° of δ to hold it (perfect tracking; the tuned law's nominal flight
without disturbance peaks at 6.0°, the nonlinear plant's at 2.9°). Every
dispersed flight pays that before the wind adds its share. A launch vehicle's
program is designed the other way round: a gravity turn through max q̄, the
pitch-over done where q̄ is small.

What. With the attitude tracked perfectly (θ = θc, q = qc, e = 0) Eq. 11
leaves one state, vz, and gives δ from the moment balance:

    δ   = (q̇c - Mq qc - Mv (vz - vw)) / Mδ
    v̇z  = (Zv - Zδ Mv/Mδ) vz - Zv vw + Zq qc + Zθ ∫qc + Zδ (q̇c - Mq qc + Mv vw) / Mδ
    α   = (vz - vw) / V

(vw: the normal wind the program is biased to; none by default). Both α and
δ are affine in the program, so a correction Δqc = Σ c_j b_j(t) of raised-
cosine bumps (:class:`~lvhinf.vehicle.pitch_program.ShapedProgram`) that
minimises

    Σ_t (w(t) α)² + W_θ Σ_t ((1 - s(t)) Δθ)² + W_δ Σ_t δ² + W_s Σ_t Δq̇c² + W_c Σ_j c_j²,
    s = q̄/q̄_max,  w = max(s, W_floor)

(:data:`W_FLOOR`, :data:`W_ATTITUDE`, :data:`W_DELTA`, :data:`W_SMOOTH`,
:data:`W_RIDGE`) is one linear least-squares problem (the responses to each
bump by superposition, integrated by the trapezoidal rule on a
:data:`STEP_S` grid). The attitude is held near the base program's where q̄
is low (so the end of the flight has the same pitch-over), free where it is
high; the bumps start after the vertical rise. The weights were chosen on the
reference vehicle by the campaigns they give (200 flights of the tuned law
per candidate), not by the perfect-tracking figures alone: the program that
minimises α under perfect tracking asks for rates the loop does not follow.

On the reference vehicle the coefficients are then re-derived along the
shaped trajectory (:func:`lvhinf.vehicle.reference.reference_flight`, the
calibrated vehicle flying the new program) and the program designed again on
them, :data:`REDERIVE` times; a vehicle file's table is used as it is (its
coefficients have no physics to re-derive them from: say so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lvhinf.errors import InputError
from lvhinf.vehicle.pitch_program import DEFAULT_PROGRAM, MAX_RATE_DEG_S, PitchProgram, ShapedProgram

__all__ = ["ProgramDesign", "zero_alpha_program", "perfect_tracking", "flight_table", "STEP_S", "REDERIVE"]

#: The design grid (s).
STEP_S = 0.05
#: Bump width w (s; each spans ±2w) and spacing (s).
WIDTH_S = 4.0
#: Weights of the least-squares goal (module docstring).
W_FLOOR, W_ATTITUDE, W_DELTA, W_SMOOTH, W_RIDGE = 0.5, 0.1, 1.0, 10.0, 1e-3
#: Design-and-re-derive passes on the reference vehicle.
REDERIVE = 2
#: The nonlinear design's probe of each bump rate, its step tolerance (deg/s) and its Gauss-Newton steps.
NL_PROBE_DEG_S, NL_TOLERANCE_DEG_S, NL_ITERATIONS = 1e-3, 1e-4, 12


def perfect_tracking(table, program: PitchProgram, t, normal_wind=None):
    """(α, δ, vz) on the grid ``t`` (uniform) with the attitude tracked
    perfectly on the table's nominal coefficients (module docstring);
    ``normal_wind``: vw⊥ on ``t`` (m/s) or None."""
    t = np.asarray(t, float)
    qc, qcd, change, _ = program.profile(t)
    return _response(_coefficients(table, t), qc, qcd, change, np.zeros(t.size) if normal_wind is None else
                     np.asarray(normal_wind, float), t[1] - t[0])


def _coefficients(table, t):
    names = ("Zv", "Zq", "Ztheta", "Zdelta", "Mv", "Mq", "Mdelta", "qbar")
    missing = [n for n in names if n not in table.columns]
    if missing:
        raise InputError(f"shaping the pitch program needs the table's {', '.join(missing)} column(s) "
                         f"({table.name}); q̄ weights the angle of attack")
    c = dict(zip(names, table.values_many(names, t)))
    c["V"] = table.values_many(("V",), t)[0] if "V" in table.columns else c["Zq"]
    if np.any(c["Mdelta"] == 0.0):
        raise InputError(f"{table.name}: Mdelta is zero at some time: the nozzle has no moment to fly a program with")
    return c


def _response(c, qc, qcd, change, vw, h):
    """α, δ, vz of a program (qc, q̇c, ∫qc of shape (T,)) or of several at once (columns, (T, k)) in the
    normal wind ``vw`` (T,); the bumps' responses are taken with zero wind (it rides on the base program's)."""
    qc, qcd, change = (np.asarray(v, float) for v in (qc, qcd, change))
    col = qc.ndim == 2
    ex = (lambda v: v[:, None]) if col else (lambda v: v)
    ratio = c["Zdelta"] / c["Mdelta"]
    a = ex(c["Zv"] - ratio * c["Mv"])
    vwx = ex(vw)
    f = -ex(c["Zv"]) * vwx + ex(c["Zq"]) * qc + ex(c["Ztheta"]) * change + ex(ratio) * (
        qcd - ex(c["Mq"]) * qc + ex(c["Mv"]) * vwx)
    vz = np.zeros(f.shape)
    lo, hi = 1.0 + h * a / 2.0, 1.0 - h * a / 2.0
    for k in range(f.shape[0] - 1):
        vz[k + 1] = (vz[k] * lo[k] + h * (f[k] + f[k + 1]) / 2.0) / hi[k + 1]
    delta = (qcd - ex(c["Mq"]) * qc - ex(c["Mv"]) * (vz - vwx)) / ex(c["Mdelta"])
    return (vz - vwx) / ex(np.maximum(c["V"], 1.0)), delta, vz


@dataclass(frozen=True, eq=False)
class ProgramDesign:
    """A shaped program and what backs it (perfect tracking, nominal coefficients)."""

    program: ShapedProgram
    table: object  # the coefficient table it flies (re-derived on the reference vehicle), with altitude if known
    rederived: bool
    before: dict  # peak |α| (deg), q̄|α| (Pa deg), |δ| (deg) of the base program
    after: dict  # the same, shaped
    largest_attitude_change_deg: float  # max |θc_shaped - θc_base|
    base: PitchProgram = DEFAULT_PROGRAM
    base_table: object = None  # the table the base program flies (the paper's trajectory on the reference vehicle)
    wind: object = None  # the wind it is biased to (altitude -> speed; a PlaneWind on the nonlinear plant), or None
    plant: str = "linear"  # what it was designed on: "linear" (Eq. 11) or "nonlinear" (the pitch-plane physics)
    vehicle: object = None  # the NonlinearVehicle of a nonlinear design

    def responses(self, t):
        """Perfect-tracking (α, δ, q̄) of the base and the shaped program on ``t`` (uniform; from 0 on the
        nonlinear plant): ((α, δ, q̄), (α, δ, q̄))."""
        t = np.asarray(t, float)
        if self.plant == "nonlinear":
            flown = self.vehicle.track([self.base, self.program], t, self.wind)
            return tuple((flown.alpha[k], flown.delta[k], flown.qbar[k]) for k in (0, 1))
        before = perfect_tracking(self.base_table, self.base, t, _normal(self.wind, self.base_table, self.base, t))
        after = perfect_tracking(self.table, self.program, t, _normal(self.wind, self.table, self.program, t))
        return ((*before[:2], self.base_table.values_many(("qbar",), t)[0]),
                (*after[:2], self.table.values_many(("qbar",), t)[0]))

    def as_dict(self) -> dict:
        return {"program": self.program.as_dict(), "rederived": self.rederived, "before": self.before,
                "after": self.after, "largest_attitude_change_deg": self.largest_attitude_change_deg,
                "designed_on": self.plant}


def _peaks(table, alpha, delta, t, qbar=None, alpha_only: bool = False) -> dict:
    if alpha_only:  # the peak α and its time alone
        return {"peak_alpha_deg": float(np.degrees(np.max(np.abs(alpha)))),
                "peak_alpha_time_s": float(t[int(np.argmax(np.abs(alpha)))])}
    qbar = table.values_many(("qbar",), t)[0] if qbar is None else qbar
    return {"peak_alpha_deg": float(np.degrees(np.max(np.abs(alpha)))),
            "peak_alpha_time_s": float(t[int(np.argmax(np.abs(alpha)))]),
            "peak_qbar_alpha_pa_deg": float(np.max(qbar * np.degrees(np.abs(alpha)))),
            "peak_delta_deg": float(np.degrees(np.max(np.abs(delta))))}


def _bumps(base: PitchProgram, t):
    """The bump centres after the vertical rise and each unit bump's (Δqc, Δq̇c, Δθ) on ``t``, (T, n) each."""
    first = base.t_vertical_s + 2.0 * WIDTH_S
    centres = np.arange(first, t[-1] + 1e-9, WIDTH_S)
    if centres.size < 2:
        raise InputError(f"the flight (to {t[-1]:g} s) is too short to shape a program after its vertical rise "
                         f"({base.t_vertical_s:g} s)")
    basis = [np.zeros((t.size, centres.size)) for _ in range(3)]
    for j, tj in enumerate(centres):
        one = ShapedProgram(**_fields(base), centres_s=(float(tj),), width_s=WIDTH_S, rates_deg_s=(1.0,))
        for b, v in zip(basis, one.correction(t)):
            b[:, j] = v
    return centres, basis


def _goal(qbar, a_bumps, d_bumps, basis, a0, d0, coef):
    """The least-squares rows and right-hand side of the module docstring's
    goal for the step Δc from the bump rates ``coef`` (deg/s), where α and δ
    are ``a0``, ``d0`` and their sensitivities to the rates ``a_bumps``,
    ``d_bumps`` (T, n): the goal is exact for a linear response."""
    share = qbar / np.max(qbar)
    w_alpha = np.maximum(share, W_FLOOR)
    w_att = math.sqrt(W_ATTITUDE) * (1.0 - share)
    ridge = math.sqrt(W_RIDGE) * math.radians(1.0)  # W_RIDGE weighs the rates in rad/s; the unknowns are in deg/s
    rows = np.vstack([w_alpha[:, None] * a_bumps, w_att[:, None] * basis[2], math.sqrt(W_DELTA) * d_bumps,
                      math.sqrt(W_SMOOTH) * basis[1], ridge * np.eye(coef.size)])
    rhs = np.concatenate([-w_alpha * a0, -w_att * (basis[2] @ coef), -math.sqrt(W_DELTA) * d0,
                          -math.sqrt(W_SMOOTH) * (basis[1] @ coef), -ridge * coef])
    return rows, rhs


def _program(base, centres, coef, note) -> ShapedProgram:
    return ShapedProgram(**_fields(base), centres_s=tuple(float(x) for x in centres), width_s=WIDTH_S,
                         rates_deg_s=tuple(float(x) for x in coef), note=note)


def _shape(table, base: PitchProgram, t, vw, note) -> ShapedProgram:
    c = _coefficients(table, t)
    h = t[1] - t[0]
    centres, basis = _bumps(base, t)
    a_bumps, d_bumps, _ = _response(c, *basis, np.zeros(t.size), h)
    qc0, qcd0, change0, _ = base.profile(t)
    a0, d0, _ = _response(c, qc0, qcd0, change0, vw, h)
    rows, rhs = _goal(c["qbar"], a_bumps, d_bumps, basis, a0, d0, np.zeros(centres.size))
    coef, *_ = np.linalg.lstsq(rows, rhs, rcond=None)
    if not np.all(np.isfinite(coef)):
        raise InputError(f"{table.name}: shaping the program gave no finite correction (check the table's "
                         "coefficients)")
    return _program(base, centres, coef, note)


def _shape_nonlinear(vehicle, base: PitchProgram, t, wind, note) -> ShapedProgram:
    """The same goal on the nonlinear plant's attitude-tracking flights
    (:meth:`~lvhinf.vehicle.nonlinear.NonlinearVehicle.track`, the air-
    relative α, counted from ALPHA_MIN_AIRSPEED_M_S of speed on as the
    campaigns count it): Gauss-Newton on the bump rates, the sensitivities
    by forward differences of :data:`NL_PROBE_DEG_S`, the q̄ weights those
    of the current iterate (held over each step: the fixed point is that of
    the reweighted goal), to a step below :data:`NL_TOLERANCE_DEG_S` (at
    most :data:`NL_ITERATIONS`)."""
    from lvhinf.sim.forms import ALPHA_MIN_AIRSPEED_M_S

    centres, basis = _bumps(base, t)
    n = centres.size
    coef = np.zeros(n)
    for _ in range(NL_ITERATIONS):
        programs = [_program(base, centres, coef, note)] + [
            _program(base, centres, coef + NL_PROBE_DEG_S * np.eye(n)[j], note) for j in range(n)]
        flown = vehicle.track(programs, t, wind)
        if not np.all(np.isfinite(flown.delta)):
            raise InputError("shaping the program on the nonlinear plant: no nozzle deflection holds the attitude "
                             "at some time (the program or the wind asks for more moment than the vehicle has)")
        moving = (flown.u[0] >= ALPHA_MIN_AIRSPEED_M_S).astype(float)  # at lift-off any wind is any angle
        alpha = flown.alpha * moving
        a_bumps = (alpha[1:] - alpha[0]).T / NL_PROBE_DEG_S
        d_bumps = (flown.delta[1:] - flown.delta[0]).T / NL_PROBE_DEG_S
        rows, rhs = _goal(flown.qbar[0], a_bumps, d_bumps, basis, alpha[0], flown.delta[0], coef)
        step, *_ = np.linalg.lstsq(rows, rhs, rcond=None)
        coef = coef + step
        if not np.all(np.isfinite(coef)) or np.max(np.abs(coef)) + NL_PROBE_DEG_S > MAX_RATE_DEG_S:
            raise InputError("shaping the program on the nonlinear plant did not converge (the bump rates ran "
                             f"beyond {MAX_RATE_DEG_S:g} deg/s)")
        if np.max(np.abs(step)) < NL_TOLERANCE_DEG_S:
            return _program(base, centres, coef, note)
    raise InputError(f"shaping the program on the nonlinear plant did not converge in {NL_ITERATIONS} Gauss-Newton "
                     f"steps (last step {np.max(np.abs(step)):.3g} deg/s)")


def _fields(p: PitchProgram) -> dict:
    return {"theta0_deg": p.theta0_deg, "t_vertical_s": p.t_vertical_s, "t_ramp_s": p.t_ramp_s,
            "q_peak_deg_s": p.q_peak_deg_s, "tau_s": p.tau_s}


def flight_table(program: PitchProgram, t_end_s: float = 150.0):
    """The reference vehicle (its calibration of the paper's program) flying
    ``program``: its coefficient table re-derived along that trajectory, with
    the altitude (m) as a column (the campaigns' jet stream blows along it)."""
    from lvhinf.vehicle.reference import calibration, reference_flight, reference_table

    flight = reference_flight(program=program, calibration=calibration(), t_end_s=t_end_s)
    return _with_altitude(reference_table(flight), flight.altitude, program)


def _with_altitude(table, altitude, program):
    """``table`` with the trajectory's altitude (m) as a column, named for the program it flies."""
    from lvhinf.vehicle.table import CoefficientTable

    return CoefficientTable(table.time, {**table.columns, "altitude": altitude},
                            {**table.units, "altitude": "m"}, table.interpolation,
                            source="lvhinf reference vehicle flying a shaped pitch program"
                            + (f" ({program.note})" if getattr(program, "note", "") else ""))


def _normal(wind, table, program, t):
    """vw⊥ on ``t``: the horizontal wind ``wind(h)`` along the table's altitude, normal to the program's attitude
    (as a campaign blows it)."""
    from lvhinf.vehicle.disturbances import normal_wind

    if wind is None:
        return np.zeros(t.size)
    if "altitude" not in table.columns:
        raise InputError(f"{table.name}: biasing the program to a wind needs the table's altitude column [m] (the "
                         "wind blows along it)")
    h = table.values_many(("altitude",), t)[0]
    vw = normal_wind(np.asarray(wind(np.maximum(h, 0.0)), float).reshape(t.size), program.attitude(t))
    if not np.all(np.isfinite(vw)):
        raise InputError("the wind the program is biased to is not finite along the flight")
    return vw


def zero_alpha_program(table=None, *, base: PitchProgram = DEFAULT_PROGRAM, wind=None, t_end_s: float = 150.0,
                       note: str | None = None, plant: str = "linear", vehicle=None) -> ProgramDesign:
    """The program of ``base``'s family shaped for (near) zero α through the
    high-q̄ region (module docstring) on ``table`` (None: the reference
    vehicle, its coefficients re-derived along the shaped trajectory).
    ``wind``: the horizontal wind the program is biased to, a callable of
    altitude (m) -> speed (m/s) such as
    :class:`~lvhinf.vehicle.disturbances.WindProfile` (None: no wind), blown
    normal to the program's attitude along the table's altitude as a
    campaign blows it.

    ``plant="nonlinear"``: designed on the nonlinear pitch plane instead
    (``vehicle``, a :class:`~lvhinf.vehicle.nonlinear.NonlinearVehicle`;
    default the reference vehicle), its own trajectory and air-relative α
    under attitude tracking, the wind a WindProfile (or a PlaneWind: scale,
    shift and direction) along the flight's own altitude; the table returned
    is the reference vehicle's coefficients re-derived along the program."""
    if not isinstance(base, PitchProgram) or isinstance(base, ShapedProgram):
        raise InputError("base must be a plain PitchProgram (the family the shaped program corrects)")
    if isinstance(t_end_s, bool) or not isinstance(t_end_s, (int, float)) or not 10.0 <= t_end_s <= 1000.0:
        raise InputError(f"t_end_s must be a flight time in [10, 1000] s; got {t_end_s!r:.40}")
    if plant == "nonlinear":
        if table is not None:
            raise InputError("the nonlinear design flies the vehicle's own physics: give vehicle= (a "
                             "NonlinearVehicle), not a coefficient table")
        return _nonlinear_design(vehicle, base, wind, t_end_s, note)
    if plant != "linear":
        raise InputError(f"plant must be 'linear' or 'nonlinear'; got {plant!r:.40}")
    if vehicle is not None:
        raise InputError("vehicle= is the nonlinear design's (plant='nonlinear'); the linear design takes a table")
    if wind is not None and not callable(wind):
        raise InputError(f"wind must be a callable of altitude (m) -> horizontal speed (m/s), e.g. WindProfile(); "
                         f"got {type(wind).__name__}")
    rederive = table is None
    if rederive:
        if base != DEFAULT_PROGRAM:
            raise InputError("the reference vehicle is calibrated to the paper's program: shape that one (base), or "
                             "give a vehicle table")
        t_end_s = min(t_end_s, 150.0)
        table = flight_table(base, t_end_s)
    t0, t1 = table.span
    if t0 > 0.0 or t1 < t_end_s - 1e-9:
        raise InputError(f"{table.name} spans {t0:g}-{t1:g} s: shaping the program needs it from lift-off (0 s) to "
                         f"{t_end_s:g} s")
    n = int(round(t_end_s / STEP_S))
    t = np.linspace(0.0, n * STEP_S, n + 1)
    note = note if note is not None else ("zero α in no wind" if wind is None else "zero α in the given wind")
    table0 = table
    vw = _normal(wind, table, base, t)
    a0, d0, _ = perfect_tracking(table, base, t, vw)
    before = _peaks(table, a0, d0, t)
    program = _shape(table, base, t, vw, note)
    if rederive:
        for _ in range(REDERIVE):
            table = flight_table(program, t_end_s)
            program = _shape(table, base, t, _normal(wind, table, program, t), note)
        table = flight_table(program, t_end_s)
    vw = _normal(wind, table, program, t)
    a1, d1, _ = perfect_tracking(table, program, t, vw)
    change = np.degrees(np.max(np.abs(program.attitude(t) - base.attitude(t))))
    return ProgramDesign(program, table, rederive, before, _peaks(table, a1, d1, t), float(change), base, table0,
                         wind)


def _nonlinear_design(vehicle, base, wind, t_end_s, note) -> ProgramDesign:
    from lvhinf.vehicle.disturbances import WindProfile
    from lvhinf.vehicle.nonlinear import NonlinearVehicle, PlaneWind

    vehicle = NonlinearVehicle() if vehicle is None else vehicle
    if not isinstance(vehicle, NonlinearVehicle):
        raise InputError(f"vehicle must be a NonlinearVehicle; got {type(vehicle).__name__}")
    if base != DEFAULT_PROGRAM or vehicle.program != DEFAULT_PROGRAM:
        raise InputError("the reference vehicle is calibrated to the paper's program: shape that one (base, and the "
                         "vehicle's program)")
    if wind is not None and not isinstance(wind, PlaneWind):
        if not isinstance(wind, WindProfile):
            raise InputError(f"the nonlinear design blows a WindProfile (or a PlaneWind) along the flight's own "
                             f"altitude; got {type(wind).__name__}")
        wind = PlaneWind(profile=wind, gust=None)
    t_end_s = min(t_end_s, vehicle.span[1])
    n = int(round(t_end_s / STEP_S))
    t = np.linspace(0.0, n * STEP_S, n + 1)
    note = note if note is not None else ("zero α in no wind" if wind is None else "zero α in the given wind")
    from lvhinf.sim.forms import ALPHA_MIN_AIRSPEED_M_S

    program = _shape_nonlinear(vehicle, base, t, wind, note)
    flown = vehicle.track([base, program], t, wind)
    before, after = ({**_peaks(None, flown.alpha[k], flown.delta[k], t, flown.qbar[k]),  # q̄α throughout
                      **_peaks(None, np.where(flown.u[k] >= ALPHA_MIN_AIRSPEED_M_S, flown.alpha[k], 0.0),
                               flown.delta[k], t, flown.qbar[k], alpha_only=True)} for k in (0, 1))
    change = np.degrees(np.max(np.abs(program.attitude(t) - base.attitude(t))))
    return ProgramDesign(program, _vehicle_table(vehicle, program), True, before, after, float(change), base,
                         _vehicle_table(vehicle, base), wind, "nonlinear", vehicle)


def _vehicle_table(vehicle, program):
    """The coefficient table of the nonlinear vehicle's own data flying ``program``, with its altitude column."""
    from dataclasses import replace

    flying = replace(vehicle, program=program)
    table, flight = flying.table, flying.flight
    if not np.array_equal(table.time, flight.t):
        raise InputError("the vehicle's table and trajectory are on different grids")  # one reference_flight grid
    return _with_altitude(table, flight.altitude, program)
