"""Beyond the seed's network: the analytic levels against the DEM on every topology class."""
