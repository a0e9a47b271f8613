"""Time tables of vehicle coefficients: one grid, named columns, interpolation.

A user's vehicle arrives as a table of coefficients against flight time. This
module holds the one mechanism all such tables share (strictly increasing time
grid, named columns with units, linear or shape-preserving cubic interpolation,
no extrapolation) and the two table kinds the toolkit knows:

* :class:`CoefficientTable`: the paper's body-axis coefficients (Eq. 6),
  pitch required, yaw and roll optional;
* :class:`DriftTable`: Greensite's drift-form coefficients (see
  :mod:`lvhinf.vehicle.greensite`).

File formats (CSV with a header naming each column and its unit, and JSON)
are read by :mod:`lvhinf.vehicle.io`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import ClassVar

import numpy as np
from scipy.interpolate import PchipInterpolator

from lvhinf._jit import compiled
from lvhinf._validate import readonly
from lvhinf.errors import InputError

__all__ = ["TimeTable", "CoefficientTable", "DriftTable", "INTERPOLATIONS", "PITCH", "YAW", "ROLL"]

INTERPOLATIONS = ("linear", "pchip")

#: Pitch-channel coefficients of paper Eq. 6 and their SI units.
PITCH = {
    "Zv": "1/s",
    "Zq": "m/s",
    "Ztheta": "m/s^2",
    "Zdelta": "m/s^2",
    "Mv": "1/(m s)",
    "Mq": "1/s",
    "Mdelta": "1/s^2",
}
#: Yaw-channel coefficients (Eq. 6 rows 3-4) and the pitch ones they default
#: to for an axisymmetric vehicle. Zv and Ztheta are shared by both channels.
YAW = {"Zr": "m/s", "Zdelta_r": "m/s^2", "Mvy": "1/(m s)", "Mr": "1/s", "Mdelta_r": "1/s^2"}
YAW_DEFAULTS = {"Zr": "Zq", "Zdelta_r": "Zdelta", "Mvy": "Mv", "Mr": "Mq", "Mdelta_r": "Mdelta"}
#: Roll channel (Eq. 6 row 5): no axisymmetric default.
ROLL = {"Mp": "1/s", "Mdelta_a": "1/s^2"}
#: Optional flight condition: the speed V, for the angle of attack α = vz / V
#: (Zq equals V only for a vehicle whose Zq has no other term), the
#: dynamic pressure q̄, for the load indicator q̄α, and the altitude, for
#: winds that vary with it (the jet stream of a campaign).
CONDITION = {"V": "m/s", "qbar": "Pa", "altitude": "m"}


@compiled
def _piecewise_cubic(x, c, y, t, out):
    """out[j, p] = the cubic piece of column j at t[p], c of shape
    (4, len(x) - 1, k) as :class:`scipy.interpolate.PPoly` holds it, summed
    in SciPy's order (Σ c[3-m] s^m, the powers accumulated), so the numbers
    are SciPy's bit for bit; y (k, n)
    the stored values, which a grid time returns bit for bit; t is clipped to
    the grid. A sorted t (a flight's stage grid) walks the intervals forward
    instead of searching each time."""
    n = x.size
    i = 0
    previous = -np.inf
    for p in range(t.size):
        tp = t[p]
        if tp < previous:
            i = 0
        previous = tp
        while i < n - 2 and x[i + 1] <= tp:
            i += 1
        if tp == x[i] or tp == x[i + 1]:
            g = i if tp == x[i] else i + 1
            for j in range(c.shape[2]):
                out[j, p] = y[j, g]
        else:
            s = tp - x[i]
            s2 = s * s
            s3 = s2 * s
            for j in range(c.shape[2]):
                out[j, p] = ((c[3, i, j] + c[2, i, j] * s) + c[1, i, j] * s2) + c[0, i, j] * s3


def non_increasing(time: np.ndarray) -> tuple[int, str] | None:
    """``(k, "repeats" | "decreases")`` for the first k with time[k+1] <= time[k]."""
    steps = np.diff(time)
    if not np.any(steps <= 0.0):
        return None
    k = int(np.argmax(steps <= 0.0))
    return k, "repeats" if steps[k] == 0.0 else "decreases"


@dataclass(frozen=True)
class TimeTable:
    """Columns of values on a strictly increasing time grid (s).

    ``at(t)`` interpolates every column; times outside the grid are an error,
    not an extrapolation. At a grid time the stored value is returned exactly.
    """

    time: np.ndarray
    columns: Mapping[str, np.ndarray]
    units: Mapping[str, str]
    interpolation: str = "linear"
    source: str = ""
    #: The file the table was read from ("" if none): errors about the table name it.
    path: str = field(default="", compare=False)
    _interpolants: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    REQUIRED: ClassVar[Mapping[str, str]] = {}
    OPTIONAL: ClassVar[Mapping[str, str]] = {}
    KIND: ClassVar[str] = "table"

    def __post_init__(self) -> None:
        time = np.array(self.time, dtype=float)
        where = self.KIND
        if time.ndim != 1:
            raise InputError(f"{where}: time must be 1-D; got shape {time.shape}")
        if time.size < 2:
            raise InputError(f"{where}: needs at least 2 time rows; got {time.size}")
        if not np.all(np.isfinite(time)):
            k = int(np.argmax(~np.isfinite(time)))
            raise InputError(f"{where}: time row {k} is not finite ({time[k]})")
        fault = non_increasing(time)
        if fault is not None:
            k, what = fault
            raise InputError(
                f"{where}: time {what} at rows {k} and {k + 1} ({time[k]:g} s then {time[k + 1]:g} s); "
                "the grid must be strictly increasing"
            )
        if self.interpolation not in INTERPOLATIONS:
            raise InputError(f"{where}: interpolation must be one of {INTERPOLATIONS}; got {self.interpolation!r}")
        known = {**self.REQUIRED, **self.OPTIONAL}
        unknown = sorted(set(self.columns) - set(known))
        if unknown:
            raise InputError(f"{where}: unknown column(s) {unknown}; known: {sorted(known)}")
        missing = [name for name in self.REQUIRED if name not in self.columns]
        if missing:
            raise InputError(f"{where}: missing required column(s) {missing}")
        cols = {}
        for name, values in self.columns.items():
            values = np.array(values, dtype=float)
            if values.shape != time.shape:
                raise InputError(
                    f"{where}: column {name} has {values.size} values for {time.size} times"
                )
            bad = ~np.isfinite(values)
            if bad.any():
                k = int(np.argmax(bad))
                raise InputError(f"{where}: column {name} row {k} (t = {time[k]:g} s) is not finite ({values[k]})")
            cols[name] = readonly(values)
        units = {name: self.units.get(name, known[name]) for name in cols}
        for name, unit in units.items():
            if unit != known[name]:
                raise InputError(
                    f"{where}: column {name} is in {unit!r}; expected {known[name]!r} (SI, no conversion is done)"
                )
        object.__setattr__(self, "time", readonly(time))
        object.__setattr__(self, "columns", MappingProxyType(cols))
        object.__setattr__(self, "units", MappingProxyType(units))

    # -- evaluation ------------------------------------------------------

    @property
    def span(self) -> tuple[float, float]:
        return float(self.time[0]), float(self.time[-1])

    def _check_times(self, t: np.ndarray) -> None:
        lo, hi = self.span
        tol = 1e-9 * max(1.0, abs(hi))
        outside = (t < lo - tol) | (t > hi + tol) | ~np.isfinite(t)
        if np.any(outside):
            bad = float(t[outside][0])
            raise InputError(
                f"{self.KIND}: time {bad!r} s is outside the table's grid [{lo:g}, {hi:g}] s "
                "(no extrapolation)"
            )

    def values(self, name: str, t) -> np.ndarray:
        """Column ``name`` at the times ``t`` (array_like), exact on grid times."""
        t = np.asarray(t, dtype=float)
        return self.values_many((name,), t.ravel())[0].reshape(t.shape)

    def values_many(self, names, t) -> np.ndarray:
        """Columns ``names`` at the times ``t`` (1-D), stacked (len(names), T):
        the same numbers as :meth:`values` column by column, with the time
        search and the interpolant shared (a flight's set-up evaluates a
        dozen columns on 300,000 stage times)."""
        names = tuple(names)
        for name in names:
            if name not in self.columns:
                raise InputError(f"{self.KIND}: no column {name!r}; have {sorted(self.columns)}")
        t = np.asarray(t, dtype=float).ravel()
        self._check_times(t)
        tc = np.clip(t, *self.span)
        stored = self._stacked(names)  # (k, n)
        if self.interpolation == "pchip":
            out = np.empty((len(names), tc.size))
            _piecewise_cubic(self.time, self._pchip_coefficients(names), stored, tc, out)
            return out
        out = np.stack([np.interp(tc, self.time, row) for row in stored])
        k = np.clip(np.searchsorted(self.time, tc), 0, self.time.size - 1)
        on_grid = np.flatnonzero(self.time[k] == tc)
        out[:, on_grid] = stored[:, k[on_grid]]  # grid times return the stored value bit for bit
        return out

    def _stacked(self, names: tuple[str, ...]) -> np.ndarray:
        """The stored columns ``names`` as one (k, n) array, made once per set
        of columns (the columns never change; the kernel's interpolant takes it
        as the writable array it was always given, so no new compile)."""
        key = ("stacked",) + names
        if key not in self._interpolants:
            self._interpolants[key] = np.stack([self.columns[name] for name in names])  # private: never handed out
        return self._interpolants[key]

    def _pchip_coefficients(self, names: tuple[str, ...]) -> np.ndarray:
        """The shape-preserving cubic pieces of the columns (SciPy's PCHIP),
        (4, n - 1, len(names)), computed once per set of columns."""
        key = ("pchip",) + names
        if key in self._interpolants:
            return self._interpolants[key]
        missing = [name for name in names if name not in self._interpolants]
        if missing:
            stacked = np.stack([self.columns[name] for name in missing], axis=1)
            c = PchipInterpolator(self.time, stacked, axis=0, extrapolate=False).c
            for j, name in enumerate(missing):
                self._interpolants[name] = np.ascontiguousarray(c[:, :, j])
        self._interpolants[key] = np.ascontiguousarray(np.stack([self._interpolants[name] for name in names], axis=2))
        return self._interpolants[key]

    def at(self, t: float) -> Mapping[str, float]:
        """Every column at time ``t`` (s), as a read-only mapping."""
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise InputError(f"{self.KIND}: time must be a number; got {t!r}") from None
        names = tuple(self.columns)
        values = self.values_many(names, np.array([t]))[:, 0]  # one search and interpolant for all columns
        return MappingProxyType({name: float(v) for name, v in zip(names, values)})

    def with_interpolation(self, interpolation: str):
        """The same data with another interpolation."""
        return type(self)(self.time, dict(self.columns), dict(self.units), interpolation, self.source)

    def frozen(self, t: float, span: tuple[float, float] | None = None):
        """The same kind of table with every column held at its value at ``t``
        over ``span`` (default: this table's span): a frozen-time LTI plant."""
        values = self.at(t)
        lo, hi = span if span is not None else self.span
        columns = {name: np.full(2, values[name]) for name in self.columns}
        return type(self)(np.array([lo, hi], float), columns, dict(self.units), "linear",
                          f"{self.source} frozen at t = {t:g} s")

    def as_dict(self) -> dict:
        """The table as plain JSON-able data (``from_dict`` reads it back bit
        for bit: floats are written as their shortest repr)."""
        return {"kind": type(self).__name__, "source": self.source, "interpolation": self.interpolation,
                "time": self.time.tolist(), "units": dict(self.units),
                "columns": {n: v.tolist() for n, v in self.columns.items()}}

    @classmethod
    def from_dict(cls, doc: dict, where: str = "table"):
        if not isinstance(doc, dict) or doc.get("kind") != cls.__name__:
            raise InputError(f"{where}: not a {cls.__name__} (kind {doc.get('kind') if isinstance(doc, dict) else doc!r:.40})")
        try:
            return cls(np.asarray(doc["time"], float), {k: np.asarray(v, float) for k, v in doc["columns"].items()},
                       dict(doc["units"]), doc["interpolation"], doc.get("source", ""))
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{where}: a malformed {cls.__name__} ({type(exc).__name__}: {str(exc)[:80]})") from None

    @property
    def digest(self) -> str:
        """A digest of the data (grid, columns, units, interpolation; not the
        source text or the path): two tables fly alike iff they agree."""
        import hashlib
        import json

        doc = self.as_dict()
        del doc["source"]
        # + 0.0: -0.0 and 0.0 fly alike (a CSV writes both as 0.0).
        doc["time"] = (self.time + 0.0).tolist()
        doc["columns"] = {n: (v + 0.0).tolist() for n, v in self.columns.items()}
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]

    @property
    def name(self) -> str:
        """What the table is called in notes: its file's name, else its source."""
        from pathlib import Path

        return Path(self.path).name if self.path else (self.source or self.KIND)

    def __len__(self) -> int:
        return int(self.time.size)

    def __repr__(self) -> str:
        lo, hi = self.span
        source = self.source if len(self.source) <= 80 else self.source[:77] + "..."
        return (f"{type(self).__name__}({self.KIND}, {lo:g}-{hi:g} s, {self.time.size} rows, {self.interpolation}; "
                f"columns {', '.join(self.columns)}; source {source!r})")


@dataclass(frozen=True, repr=False)
class CoefficientTable(TimeTable):
    """Body-axis coefficients of paper Eq. 6 against flight time.

    Pitch columns Zv, Zq, Ztheta, Zdelta, Mv, Mq, Mdelta are required. Yaw
    columns default to the pitch ones (axisymmetric vehicle); roll columns
    (Mp, Mdelta_a) are optional and have no default.
    """

    REQUIRED: ClassVar[Mapping[str, str]] = PITCH
    OPTIONAL: ClassVar[Mapping[str, str]] = {**YAW, **ROLL, **CONDITION}
    KIND: ClassVar[str] = "coefficient table"

    def at(self, t: float) -> Mapping[str, float]:
        values = dict(super().at(t))
        for yaw, pitch in YAW_DEFAULTS.items():
            values.setdefault(yaw, values[pitch])
        return MappingProxyType(values)


#: Greensite drift-form quantities and their units (see the data set's README).
DRIFT = {
    "V": "m/s",
    "A6": "1/s^2",
    "K1": "1/s^2",
    "a1": "1/s",
    "a3": "m/s^2",
    "a4": "m/s^2",
}
DRIFT_OPTIONAL = {
    "omega": "rad/s",
    "sigma_ins": "-",
    "phi_ins": "-",
    "phi_tvc": "-",
    "Q": "Pa",
    "Tc": "N",
    "Alt": "m",
    "-phi_tvc*Tc": "-",
    "Mach": "-",
}


@dataclass(frozen=True, repr=False)
class DriftTable(TimeTable):
    """Greensite drift-form coefficients (V, A6, K1, a1, a3, a4, ...) against time."""

    REQUIRED: ClassVar[Mapping[str, str]] = DRIFT
    OPTIONAL: ClassVar[Mapping[str, str]] = DRIFT_OPTIONAL
    KIND: ClassVar[str] = "drift table"
