"""Controller plugins: the interface, the registry and the built-in controllers."""

from fuzzy_mujoco.controllers.controller import (
    ENTRY_POINT_GROUP,
    SIGNALS,
    Controller,
    ControllerStages,
    Observation,
    PlantInfo,
    available_controllers,
    get_controller_class,
    no_advance,
    register_controller,
)

__all__ = [
    "ENTRY_POINT_GROUP",
    "SIGNALS",
    "Controller",
    "ControllerStages",
    "Observation",
    "PlantInfo",
    "available_controllers",
    "get_controller_class",
    "no_advance",
    "register_controller",
]
