"""Margins of the pitch, yaw and roll loops (:mod:`lvhinf.control.channels`)
at a flight time, each crossing checked independently as the pitch margins
are (:func:`lvhinf.analysis.margins.check_margins`)."""

from __future__ import annotations

import numpy as np

from lvhinf._validate import named_errors
from lvhinf.analysis.margins import MarginsAt, check_margins, margins_at
from lvhinf.control.channels import (CHANNELS, ROLL_MEASUREMENTS, RollDesign, roll_actuator_loop, roll_coefficients,
                                     yaw_table)
from lvhinf.control.controllers import as_controller
from lvhinf.core.margins import loop_margins
from lvhinf.errors import InputError
from lvhinf.vehicle.actuators import PAPER_GYRO, PAPER_SERVO, RateGyro, Servo

__all__ = ["roll_margins_at", "channel_margins_at"]


@named_errors
def roll_margins_at(vehicle, controller, *, time_s: float, servo: Servo | None = PAPER_SERVO,
                    gyro: RateGyro | None = PAPER_GYRO, skew: float = 0.0):
    """Margins of the roll loop at ``time_s`` (servo and gyro in the loop by
    default), each crossing checked independently."""
    mp, md = roll_coefficients(vehicle, time_s)
    if isinstance(controller, RollDesign):
        controller = controller.controller
    c = as_controller(controller, measurements=ROLL_MEASUREMENTS)
    if c.n_states or c.per_flight or tuple(c.measurements) != ROLL_MEASUREMENTS:
        raise InputError(f"the roll loop takes one static gain on {', '.join(ROLL_MEASUREMENTS)}; got "
                         f"{c.name!r} on {', '.join(c.measurements)} with {c.n_states} states")
    _, _, _, Dk = c.matrices(np.array([float(time_s)]))
    if not np.all(np.abs(Dk) <= 1e8):
        raise InputError(f"roll gain {(-Dk[0, 0]).tolist()}: beyond 1e8 the loop's frequency response is dominated "
                         "by round-off; rescale the problem")
    loop = roll_actuator_loop(mp, md, -Dk[0], servo, gyro)
    m = loop_margins(loop.A, loop.B, loop.C, loop.D, skew=skew)
    check_margins(loop, m)
    return MarginsAt(float(time_s), loop, m)


@named_errors
def channel_margins_at(vehicle, controller, channel: str, *, time_s: float, servo: Servo | None = PAPER_SERVO,
                       gyro: RateGyro | None = PAPER_GYRO):
    """Margins of ``channel``'s loop at ``time_s``."""
    if channel not in CHANNELS:
        raise InputError(f"channel {channel!r:.40}; expected one of {', '.join(CHANNELS)}")
    if channel == "roll":
        return roll_margins_at(vehicle, controller, time_s=time_s, servo=servo, gyro=gyro)
    if channel == "yaw":
        vehicle = yaw_table(vehicle)
    return margins_at(vehicle, controller, time_s=time_s, servo=servo, gyro=gyro)


