"""The fidelity ladder: cost and error of every model level (``run.py``)."""
