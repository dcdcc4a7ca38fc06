"""Plants: one file per plant (the arm of eq. 76, the academic plant of eq. 78, any MJCF arm) and their registry.

A third-party plant subclasses :class:`Plant` (docs/plants.md) and registers through the entry-point
group ``fuzzy_mujoco.plants``.
"""

from fuzzy_mujoco.plants.plant import (
    Plant,
    PlantError,
    available_plants,
    get_plant_class,
    register_plant,
)

__all__ = ["Plant", "PlantError", "available_plants", "get_plant_class", "register_plant"]
