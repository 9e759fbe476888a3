"""Timings of the analytic pass, the batch, screening, the DEM and the derivations."""
