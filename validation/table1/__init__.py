"""The seed's Table 1: N0 and xi0 from the DEM (``run.py``)."""
