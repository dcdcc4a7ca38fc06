"""Controller plugins: the interface, the registry and the built-in controllers."""

from fuzzy_mujoco.controllers.controller import (
    ENTRY_POINT_GROUP,
    SIGNALS,
    Controller,
    ControllerStages,
    Observation,
    PlantInfo,
    SignalOffsets,
    available_controllers,
    get_controller_class,
    no_advance,
    register_controller,
)
from fuzzy_mujoco.jit import stage
from fuzzy_mujoco.keys import List, Section, Vec

__all__ = [
    "ENTRY_POINT_GROUP",
    "SIGNALS",
    "Controller",
    "ControllerStages",
    "Observation",
    "List",
    "PlantInfo",
    "Section",
    "SignalOffsets",
    "Vec",
    "available_controllers",
    "get_controller_class",
    "no_advance",
    "register_controller",
    "stage",
]
