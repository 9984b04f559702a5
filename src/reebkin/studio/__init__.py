"""Users' own studios: a studio directory read in its own layout, and checked before a run."""
