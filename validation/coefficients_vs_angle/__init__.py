"""Transmission and energy coefficients against the junction angle (``run.py``)."""
