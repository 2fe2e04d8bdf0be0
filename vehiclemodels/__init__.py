"""What a rail vehicle is and how it is judged: data, design variables, contact laws, the
backend port and the analyses. Imports no engine (engines live in :mod:`railmdo.adapters`)."""

from railmdo.vehiclemodels.design import DesignSpace, DesignVariable
from railmdo.vehiclemodels.port import (
    Backend,
    BackendBase,
    Capability,
    CapabilityError,
    LateralMatrices,
)
from railmdo.vehiclemodels.stability import (
    StabilityOptions,
    StabilityResult,
    analyse,
    critical_speed,
)
from railmdo.vehiclemodels.vehicle import PRESETS, Vehicle, VehicleError, load_vehicle

__all__ = [
    "PRESETS",
    "Backend",
    "BackendBase",
    "Capability",
    "CapabilityError",
    "DesignSpace",
    "DesignVariable",
    "LateralMatrices",
    "StabilityOptions",
    "StabilityResult",
    "Vehicle",
    "VehicleError",
    "analyse",
    "critical_speed",
    "load_vehicle",
]
