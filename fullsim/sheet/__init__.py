"""Immersed-boundary elastic sheet with catalytic patches (Manna et al. 2020, eqns 1, 4-6)."""
