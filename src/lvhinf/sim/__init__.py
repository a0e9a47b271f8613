"""Closed-loop flights: one compiled kernel for every controller and both plant forms."""

from lvhinf.sim.closed_loop import FlightSummary, SimulationConfig, SimulationResult, simulate

__all__ = ["simulate", "SimulationConfig", "SimulationResult", "FlightSummary"]
