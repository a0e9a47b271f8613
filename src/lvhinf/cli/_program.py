"""The --program option of campaign and tune: the paper's pitch program, one
shaped for near-zero α (:mod:`lvhinf.studies.trajectory`), or a program file."""

from __future__ import annotations

import json
from pathlib import Path

from lvhinf.errors import InputError

PROGRAM_HELP = ("the pitch program (linear or nonlinear plant): 'paper' (the paper's, the default), 'zero-alpha' (shaped for "
                "near-zero angle of attack through the high-q̄ region in no wind), 'mean-wind' (the same, biased to "
                "the campaigns' undispersed jet stream), or a program file (.json, as campaign and tune write it); "
                "designed on Eq. 11, the reference vehicle's coefficients re-derived along the shaped trajectory (about "
                "20 s); with --plant nonlinear designed on the nonlinear pitch plane instead (its own trajectory and "
                "air-relative α; about 10 s)")


#: The --program names that design a program (the others are the paper's or a file).
DESIGNED = ("zero-alpha", "mean-wind")


def program_option(name: str, *, table, t_end_s: float, plant: str = "linear", wind_profile=None, physics=None):
    """(ProgramDesign or None, the program as data or None, a line saying what
    it is) of ``--program name``; ``table``: the vehicle file's table (None:
    the reference vehicle); ``physics``: the nonlinear vehicle's options a
    program is designed on there (None: the default physics)."""
    if name == "paper":
        return None, None, ""
    if plant not in ("linear", "nonlinear"):
        raise InputError(f"--program {name}: a shaped pitch program is flown on the linear plant or the nonlinear "
                         f"pitch plane; the {plant} plant flies the paper's program")
    from lvhinf.studies.trajectory import zero_alpha_program
    from lvhinf.vehicle.pitch_program import ShapedProgram

    if name in DESIGNED:
        if name == "mean-wind" and wind_profile is not None:
            raise InputError("--program mean-wind biases the program to the built-in jet stream; with --wind-profile "
                             "give a program file instead")
        from lvhinf.vehicle.disturbances import WindProfile

        design = zero_alpha_program(table, wind=WindProfile() if name == "mean-wind" else None, t_end_s=t_end_s,
                                    note=("zero α in no wind" if name == "zero-alpha" else
                                          "zero α in the undispersed jet stream")
                                    + (" (nonlinear plant)" if plant == "nonlinear" else ""), plant=plant,
                                    vehicle=_physics_vehicle(physics) if plant == "nonlinear" else None)
        return design, design.program.as_dict(), program_words(design)
    path = Path(name)
    if path.suffix.lower() != ".json":
        raise InputError(f"--program {name!r:.60}: expected paper, zero-alpha, mean-wind or a program file (.json)")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"--program {name}: no such file") from None
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise InputError(f"--program {name}: not a readable JSON file ({str(exc)[:120]})") from None
    program = ShapedProgram.from_dict(doc.get("program", doc) if isinstance(doc, dict) else doc, str(path))
    return None, program.as_dict(), f"program: {path.name} ({program.note or 'a shaped program'})"


def program_words(design) -> str:
    """One line on a shaped program and what it buys (perfect tracking)."""
    b, a = design.before, design.after
    on = "the nonlinear plant" if design.plant == "nonlinear" else "the nominal coefficients"
    return (f"program: {design.program.note} (perfect tracking on {on}: peak q̄α "
            f"{b['peak_qbar_alpha_pa_deg']:.0f} -> {a['peak_qbar_alpha_pa_deg']:.0f} Pa deg, peak δ "
            f"{b['peak_delta_deg']:.2f} -> {a['peak_delta_deg']:.2f} deg; attitude within "
            f"{design.largest_attitude_change_deg:.1f} deg of the paper's"
            + ("; coefficients re-derived along it)" if design.rederived else
               "; the table's coefficients as they are)"))


def _physics_vehicle(physics):
    """The reference vehicle with the physics options ``physics`` (None: the default)."""
    from lvhinf.vehicle.nonlinear import NonlinearVehicle

    return NonlinearVehicle(**(physics or {}))
