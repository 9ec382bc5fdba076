"""MR damper force models behind one interface (SI units), and a test rig to drive them."""

from mr_suspension_env.dampers.anfis import (
    AnfisDamper,
    AnfisFileError,
    AnfisInput,
    AnfisNetwork,
    TrainedDomain,
)
from mr_suspension_env.dampers.base import DamperModel
from mr_suspension_env.dampers.forms import compiled_form, register_compiled_form
from mr_suspension_env.dampers.linear import LinearDamper
from mr_suspension_env.dampers.lugre import LuGreDamper, LuGreFileError
from mr_suspension_env.dampers.rig import (
    drive,
    make_damper,
    relative_error,
    sinusoid,
    steady_loop,
)

__all__ = [
    "AnfisDamper",
    "AnfisFileError",
    "AnfisInput",
    "AnfisNetwork",
    "DamperModel",
    "LinearDamper",
    "LuGreDamper",
    "LuGreFileError",
    "TrainedDomain",
    "compiled_form",
    "drive",
    "make_damper",
    "register_compiled_form",
    "relative_error",
    "sinusoid",
    "steady_loop",
]
