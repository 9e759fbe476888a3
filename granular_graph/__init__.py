"""granular-graph: networks of granular chains that split, bend and recombine solitary waves."""
__version__ = "0.1.0"
