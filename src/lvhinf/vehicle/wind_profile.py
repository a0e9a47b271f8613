"""Measured wind profiles: a sounding (altitude, speed, direction) from a
CSV file, and the wind it blows in the flight's pitch plane.

File format (one header row naming each column and its unit, then one row
per level, altitude strictly increasing)::

    altitude [m],speed [m/s],direction [deg]
    0,3.1,270
    1000,7.4,265
    ...

Units: altitude in ``m``, ``km`` or ``ft``; speed in ``m/s``, ``kt`` or
``km/h``; direction in ``deg``, meteorological: where the wind blows
*from*, clockwise from north, in [0, 360]. Lines starting with ``#`` are
comments. Errors name the file, line and column.

In the pitch plane of a flight launched towards azimuth A (clockwise from
north), the sounding's horizontal wind has the component along downrange

    W(h) = -speed(h) cos(direction(h) - A)

(a wind from behind the vehicle, direction A + 180, is +speed: it blows
towards downrange, as the built-in jet stream does), linear in altitude
between the levels. Above the sounding's top the wind is what ``above``
says: ``"zero"`` (none) or ``"hold"`` (the top level's); a flight that climbs
above it without one of those is refused, by name.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass

import numpy as np

from lvhinf.errors import InputError

__all__ = ["WindSounding", "read_wind_profile", "ABOVE"]

#: What a sounding assumes above its top level.
ABOVE = ("zero", "hold")

_ALTITUDE = {"m": 1.0, "km": 1000.0, "ft": 0.3048}
_SPEED = {"m/s": 1.0, "kt": 1852.0 / 3600.0, "km/h": 1.0 / 3.6}
_HEADER = re.compile(r"^\s*(altitude|speed|direction)\s*\[\s*([^\]]+?)\s*\]\s*$", re.IGNORECASE)


@dataclass(frozen=True, eq=False)
class WindSounding:
    """A wind profile: levels of altitude (m, strictly increasing), speed
    (m/s, >= 0) and meteorological direction (deg from north, [0, 360])."""

    altitude_m: np.ndarray
    speed_m_s: np.ndarray
    direction_deg: np.ndarray
    source: str = "wind profile"

    def __post_init__(self) -> None:
        arrays = []
        for name in ("altitude_m", "speed_m_s", "direction_deg"):
            a = np.array(getattr(self, name), dtype=float)
            if a.ndim != 1:
                raise InputError(f"{self.source}: {name} must be one value per level; got shape {a.shape}")
            if not np.all(np.isfinite(a)):
                raise InputError(f"{self.source}: {name} has a non-finite value at level {int(np.argmin(np.isfinite(a)))}")
            arrays.append(a)
        h, v, d = arrays
        if not (h.size == v.size == d.size) or h.size < 2:
            raise InputError(f"{self.source}: a profile needs at least two levels, each with altitude, speed and "
                             f"direction (got {h.size}, {v.size}, {d.size})")
        step = np.diff(h)
        if np.any(step <= 0):
            k = int(np.argmax(step <= 0)) + 1
            raise InputError(f"{self.source}: altitude must increase strictly from level to level; level {k} is at "
                             f"{h[k]:g} m after {h[k - 1]:g} m")
        if np.any(v < 0):
            k = int(np.argmax(v < 0))
            raise InputError(f"{self.source}: speed must be >= 0; level {k} has {v[k]:g} m/s")
        if np.any((d < 0) | (d > 360)):
            k = int(np.argmax((d < 0) | (d > 360)))
            raise InputError(f"{self.source}: direction must lie in [0, 360] deg (where the wind blows from, "
                             f"clockwise from north); level {k} has {d[k]:g}")
        for name, a in zip(("altitude_m", "speed_m_s", "direction_deg"), arrays, strict=True):
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def top_m(self) -> float:
        return float(self.altitude_m[-1])

    def downrange(self, altitude_m, azimuth_deg: float, *, above: str | None = None) -> np.ndarray:
        """W(h): the component towards downrange of a flight launched towards
        ``azimuth_deg`` (m/s; the module's formula), linear between levels;
        below the first level the first level's; above the top ``above``
        ("zero", "hold"; None: an altitude above the top is an error)."""
        h = np.asarray(altitude_m, float)
        if not (isinstance(azimuth_deg, (int, float)) and not isinstance(azimuth_deg, bool)
                and math.isfinite(azimuth_deg)):
            raise InputError(f"the launch azimuth must be a finite number of degrees; got {azimuth_deg!r:.40}")
        if above is not None and above not in ABOVE:
            raise InputError(f"above must be one of {', '.join(ABOVE)} (or None); got {above!r:.40}")
        high = h > self.top_m
        if above is None and np.any(high):
            raise InputError(f"{self.source}: the sounding stops at {self.top_m:g} m and the flight climbs to "
                             f"{float(np.max(h)):g} m; say what is assumed above it (zero: no wind there; hold: "
                             "the top level's wind)")
        a = math.radians(azimuth_deg)
        d = np.radians(self.direction_deg)
        # Interpolate the wind's components, not its speed and direction (a
        # direction through north would otherwise swing the long way round).
        east = -self.speed_m_s * np.sin(d)
        north = -self.speed_m_s * np.cos(d)
        along = east * math.sin(a) + north * math.cos(a)
        w = np.interp(h, self.altitude_m, along)
        if above == "zero":
            w = np.where(high, 0.0, w)
        return w

    def as_dict(self) -> dict:
        return {"altitude_m": self.altitude_m.tolist(), "speed_m_s": self.speed_m_s.tolist(),
                "direction_deg": self.direction_deg.tolist(), "source": self.source}

    @classmethod
    def from_dict(cls, doc: dict, where: str = "wind profile") -> WindSounding:
        try:
            return cls(np.asarray(doc["altitude_m"], float), np.asarray(doc["speed_m_s"], float),
                       np.asarray(doc["direction_deg"], float), str(doc.get("source", where)))
        except KeyError as exc:
            raise InputError(f"{where}: the key {exc} is missing") from None
        except (TypeError, ValueError) as exc:
            raise InputError(f"{where}: not a wind profile ({exc})") from None


def read_wind_profile(path) -> WindSounding:
    """A sounding CSV (see the module); errors name the file, line and column."""
    from lvhinf.vehicle.io import _existing_file, _number, _text

    path = _existing_file(path)  # a folder, a device or no file at all: named
    text = _text(path)  # UTF-8 (a BOM accepted); a binary or empty file: named
    rows = [(n, r) for n, r in enumerate(csv.reader(io.StringIO(text)), start=1)
            if r and not r[0].lstrip().startswith("#") and any(c.strip() for c in r)]
    if not rows:
        raise InputError(f"{path}: no header (expected one such as 'altitude [m],speed [m/s],direction [deg]')")
    line, header = rows[0]
    columns, scale = {}, {}
    for j, cell in enumerate(header, start=1):
        m = _HEADER.match(cell)
        if not m:
            hint = " (the columns are separated by commas)" if ";" in cell or "\t" in cell else ""
            raise InputError(f"{path}:{line}: column {j} header {cell.strip()!r:.40}: expected 'altitude [m]', "
                             f"'speed [m/s]' or 'direction [deg]' (units in brackets){hint}")
        name, unit = m.group(1).lower(), m.group(2)
        units = {"altitude": _ALTITUDE, "speed": _SPEED, "direction": {"deg": 1.0}}[name]
        if unit not in units:
            raise InputError(f"{path}:{line}: column {j} ({name}): unit [{unit}] not known; use one of "
                             f"{', '.join(f'[{u}]' for u in units)}")
        if name in columns:
            raise InputError(f"{path}:{line}: column {j}: a second {name} column")
        columns[name], scale[name] = j - 1, units[unit]
    missing = [n for n in ("altitude", "speed", "direction") if n not in columns]
    if missing:
        raise InputError(f"{path}:{line}: no {', '.join(missing)} column (the header needs altitude, speed and "
                         "direction, each with its unit)")
    values = {n: [] for n in columns}
    for line, row in rows[1:]:
        if len(row) != len(header):
            raise InputError(f"{path}:{line}: {len(row)} values; the header has {len(header)} columns")
        for name, j in columns.items():
            v = _number(row[j], f"{path}:{line}: column {j + 1} ({name})")
            if name == "direction" and not 0.0 <= v <= 360.0:
                raise InputError(f"{path}:{line}: column {j + 1} (direction): {v:g} deg is outside [0, 360] "
                                 "(where the wind blows from, clockwise from north)")
            if name == "speed" and v < 0.0:
                raise InputError(f"{path}:{line}: column {j + 1} (speed): {v:g} is negative")
            values[name].append(v * scale[name])
        h = values["altitude"]
        if len(h) > 1 and h[-1] <= h[-2]:
            raise InputError(f"{path}:{line}: column {columns['altitude'] + 1} (altitude): {row[columns['altitude']].strip()} "
                             f"does not increase on the level before; altitude must increase strictly")
    if len(values["altitude"]) < 2:
        raise InputError(f"wind profile {path}: needs at least two levels below the header")
    return WindSounding(np.array(values["altitude"]), np.array(values["speed"]), np.array(values["direction"]),
                        source=path.name)
