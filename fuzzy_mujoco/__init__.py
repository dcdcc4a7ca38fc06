"""fuzzy-mujoco: a MuJoCo testbed for the adaptive fuzzy controllers of Boulkroune et al. (2009)."""

__version__ = "0.1.0"
