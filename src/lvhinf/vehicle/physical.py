"""Physical dispersions of the reference vehicle, re-derived into coefficients.

The reference vehicle's coefficients follow from physics along its nominal
trajectory (:mod:`lvhinf.vehicle.reference`): with N_α = q̄ S C_Nα, I = m k²
and the gimballed thrust T_c = κ T,

    Zv = -N_α/(m V),   Mv = N_α (x_cg - x_cp)/(I V),   Mq = q̄ S d² C_mq/(2 V I),
    Zδ = -T_c/m,       Mδ = -T_c (x_gimbal - x_cg)/I.

A flight whose C_Nα is f_N times the nominal, whose centre of pressure and
centre of gravity lie Δx_cp and Δx_cg further aft, whose thrust, mass (and so
inertia, k² kept), gimballed fraction and C_mq are f_T, f_m, f_κ and f_q
times the nominal has, exactly,

    Zv' = (f_N/f_m) Zv
    Mv' = (f_N/f_m) [Mv + (Δx_cg - Δx_cp) N_α/(I V)]
    Mq' = (f_q/f_m) Mq
    Zδ' = (f_T f_κ/f_m) Zδ
    Mδ' = (f_T f_κ/f_m) [Mδ + Δx_cg T_c/I]

and Zq = V, Zθ unchanged. Every dispersed coefficient is therefore a factor
times its nominal plus an offset times a shared time profile (the *basis*:
N_α/(I V) for Mv, T_c/I for Mδ, zero elsewhere), which is what the compiled
kernel flies (:func:`lvhinf.sim.simulate`'s ``offsets`` and ``offset_basis``).

Held nominal, and so outside these formulas: the trajectory itself (V, q̄, Mach
along time: a thrust or mass dispersion would also change the speed history),
the shift of the inertia with Δx_cg (m Δx_cg², below 0.1 % for the
centimetre-to-decimetre shifts of a dispersion) and the moment arm of the
aerodynamic damping. This is the frozen-trajectory dispersion the coefficient
factors also are.
"""

from __future__ import annotations

import numpy as np

from lvhinf._validate import named_errors
from lvhinf.errors import InputError
from lvhinf.vehicle.table import PITCH, CoefficientTable

__all__ = ["PHYSICAL_PARAMETERS", "physical_parameters", "physical_coefficients", "offset_basis"]

#: Physical parameter -> (kind, what it is); "factor" multiplies the nominal,
#: "offset" is added to it (m, positive aft).
PHYSICAL_PARAMETERS = {
    "CNalpha": ("factor", "normal-force slope C_Nα (drives Zv and Mv)"),
    "xcp_shift_m": ("offset", "centre-of-pressure shift aft, m (Mv)"),
    "xcg_shift_m": ("offset", "centre-of-gravity shift aft, m (Mv and Mδ)"),
    "thrust": ("factor", "thrust (Zδ and Mδ; the trajectory is held nominal)"),
    "mass": ("factor", "mass and inertia (all forces and moments; the trajectory is held nominal)"),
    "gimballed_fraction": ("factor", "gimballed fraction κ of the thrust (Zδ and Mδ)"),
    "Cmq": ("factor", "pitch-damping derivative C_mq (Mq)"),
}

_NOMINAL = {name: (1.0 if kind == "factor" else 0.0) for name, (kind, _) in PHYSICAL_PARAMETERS.items()}


@named_errors
def physical_parameters(params, m: int) -> dict[str, np.ndarray]:
    """Every physical parameter as an (m,) array (nominal where ``params``
    lacks it), checked: known names, finite, positive factors."""
    if not isinstance(params, dict):
        raise InputError(f"physical dispersion: params must be a dict of name -> per-flight values; got "
                         f"{type(params).__name__}")
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or not 1 <= m <= 10_000_000:
        raise InputError(f"physical dispersion: m must be a whole number of flights in [1, 10^7]; got {m!r:.40}")
    unknown = sorted(str(k) for k in set(params) - set(PHYSICAL_PARAMETERS))
    if unknown:
        raise InputError(f"physical dispersion: unknown parameter(s) {', '.join(unknown)}; known: "
                         f"{', '.join(PHYSICAL_PARAMETERS)}")
    p = {}
    for name in _NOMINAL:
        try:
            values = np.asarray(params.get(name, _NOMINAL[name]), dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"physical dispersion: {name} must be numbers; got {params[name]!r:.40}") from None
        if values.ndim > 1 or values.size not in (1, m):
            raise InputError(f"physical dispersion: {name} must be one value or one per flight ({m}); got shape "
                             f"{values.shape}")
        p[name] = np.broadcast_to(values.ravel(), (m,))
    for name in _NOMINAL:
        if not np.all(np.isfinite(p[name])):
            raise InputError(f"physical dispersion: {name} must be finite")
    for name in ("CNalpha", "thrust", "mass", "gimballed_fraction", "Cmq"):
        bad = ~((p[name] > 1e-6) & (p[name] < 1e6))
        if np.any(bad):
            raise InputError(f"physical dispersion: {name} must be a positive factor (1e-6 to 1e6); flight "
                             f"{int(np.argmax(bad))} has {float(p[name][bad][0])!r} (truncate its distribution or use a "
                             "lognormal)")
    return p


@named_errors
def physical_coefficients(params, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-flight (factors, offsets), each (m, 7) in the order of
    :data:`~lvhinf.vehicle.table.PITCH`, for the physical parameters in
    ``params`` (name -> (m,) array; a missing name is nominal). Flight k's
    coefficient j is ``factors[k, j] * c_j(t) + offsets[k, j] * basis_j(t)``."""
    p = physical_parameters(params, m)
    names = tuple(PITCH)
    factors = np.ones((m, len(names)))
    offsets = np.zeros((m, len(names)))
    aero = p["CNalpha"] / p["mass"]
    control = p["thrust"] * p["gimballed_fraction"] / p["mass"]
    factors[:, names.index("Zv")] = aero
    factors[:, names.index("Mv")] = aero
    offsets[:, names.index("Mv")] = aero * (p["xcg_shift_m"] - p["xcp_shift_m"])
    factors[:, names.index("Mq")] = p["Cmq"] / p["mass"]
    factors[:, names.index("Zdelta")] = control
    factors[:, names.index("Mdelta")] = control
    offsets[:, names.index("Mdelta")] = control * p["xcg_shift_m"]
    return factors, offsets


@named_errors
def offset_basis(flight, interpolation: str = "pchip") -> CoefficientTable:
    """The basis profiles of :func:`physical_coefficients` along a
    :class:`~lvhinf.vehicle.reference.ReferenceFlight`, as a table with the
    pitch columns (N_α/(I V) for Mv, T_c/I for Mδ, each per metre of shift;
    the other columns zero)."""
    from lvhinf.vehicle.reference import ReferenceFlight

    if not isinstance(flight, ReferenceFlight):
        raise InputError(f"offset_basis needs a ReferenceFlight (lvhinf.vehicle.reference.reference_flight()); got "
                         f"{type(flight).__name__}")
    k2 = flight.inertia / flight.mass  # N_α/(I V) = -Zv m/I and T_c/I = -Zδ m/I, as the table's nominal
    zero = np.zeros_like(flight.t)
    columns = {name: zero for name in PITCH}
    columns["Mv"] = -flight.coefficients["Zv"] / k2
    columns["Mdelta"] = -flight.coefficients["Zdelta"] / k2
    # The table keeps its columns' units; a basis column is per metre of shift.
    return CoefficientTable(flight.t, columns, dict(PITCH), interpolation,
                            source="offset basis of the reference vehicle's physical dispersions")
