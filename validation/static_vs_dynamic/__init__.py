"""Static even split, quasi-particle theory and DEM as N grows (``run.py``)."""
