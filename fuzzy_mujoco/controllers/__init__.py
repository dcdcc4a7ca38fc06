"""Controller plugins: the interface, the registry and the built-in controllers."""

from fuzzy_mujoco.controllers.controller import (
    ENTRY_POINT_GROUP,
    Controller,
    Observation,
    PlantInfo,
    available_controllers,
    get_controller_class,
    register_controller,
)

__all__ = [
    "ENTRY_POINT_GROUP",
    "Controller",
    "Observation",
    "PlantInfo",
    "available_controllers",
    "get_controller_class",
    "register_controller",
]
