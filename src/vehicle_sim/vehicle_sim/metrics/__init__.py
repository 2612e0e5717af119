"""vehicle_sim.metrics."""
