"""Closed-loop time simulation of the pitch autopilot, single and batched."""

from lvhinf.sim.closed_loop import FlightSummary, SimulationConfig, SimulationResult, simulate

__all__ = ["simulate", "SimulationConfig", "SimulationResult", "FlightSummary"]
