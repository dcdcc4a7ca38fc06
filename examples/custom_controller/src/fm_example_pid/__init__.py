"""An example fuzzy-mujoco controller plugin (see ``pid.py``)."""
