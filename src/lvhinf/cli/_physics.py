"""The nonlinear vehicle's physics options on the command line (simulate and
campaign): variable mass and a round or rotating Earth."""

from __future__ import annotations

import argparse

from lvhinf.cli._paths import number_in
from lvhinf.errors import InputError

__all__ = ["add_physics_arguments", "physics_options", "physics_words"]


def add_physics_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--variable-mass", action="store_true",
                   help="--plant nonlinear or 6dof: add jet damping, the inertia rate and the exhaust's normal "
                   "force (lvhinf.vehicle.nonlinear; off by default, as in the design model)")
    p.add_argument("--earth", choices=("flat", "round", "rotating"), default=None,
                   help="--plant nonlinear or 6dof: a flat Earth (the default, the paper's), a round one, or a "
                   "round rotating one (with --latitude-deg and --azimuth-deg)")
    p.add_argument("--latitude-deg", type=number_in(-90.0, 90.0, "the latitude lies in [-90, 90] deg"), default=None,
                   help="--earth rotating: the launch site's latitude (default 0)")
    p.add_argument("--azimuth-deg", type=number_in(-360.0, 360.0, "the azimuth lies in [-360, 360] deg"),
                   default=None, help="--earth rotating: the launch azimuth from north towards east (default 90: due "
                   "east)")


def physics_options(args) -> dict | None:
    """The NonlinearVehicle options the command line asks for (None: the
    default physics), refused by name where the plant has no physics."""
    given = [k for k, v in (("--variable-mass", args.variable_mass), ("--earth", args.earth),
                            ("--latitude-deg", args.latitude_deg), ("--azimuth-deg", args.azimuth_deg))
             if v not in (None, False)]
    if not given:
        return None
    if args.plant == "linear":
        raise InputError(f"{', '.join(given)}: options of the vehicle's physics, only with --plant nonlinear or "
                         "6dof (the linear model is the coefficient table)")
    if (args.latitude_deg is not None or args.azimuth_deg is not None) and args.earth != "rotating":
        raise InputError("--latitude-deg and --azimuth-deg set the Earth's rotation: only with --earth rotating")
    return {"variable_mass": bool(args.variable_mass), "earth": args.earth or "flat",
            "latitude_deg": 0.0 if args.latitude_deg is None else args.latitude_deg,
            "azimuth_deg": 90.0 if args.azimuth_deg is None else args.azimuth_deg}


def physics_words(vehicle) -> str:
    """How the vehicle's physics differs from the default, for a title ('' when it does not)."""
    words = []
    if vehicle.variable_mass:
        words.append("variable mass")
    if vehicle.earth == "round":
        words.append("round Earth")
    elif vehicle.earth == "rotating":
        words.append(f"rotating Earth (latitude {vehicle.latitude_deg:g} deg, azimuth {vehicle.azimuth_deg:g} deg)")
    return ", ".join(words)
