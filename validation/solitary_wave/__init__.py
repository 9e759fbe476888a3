"""Independent measurement of the discrete solitary wave's constants (``measure.py``)."""
