"""MR damper force models behind one interface (SI units); :mod:`mr_suspension_env.engine.rig`
drives them along a motion with the compiled core."""

from mr_suspension_env.dampers.anfis import (
    AnfisDamper,
    AnfisFileError,
    AnfisInput,
    AnfisNetwork,
    TrainedDomain,
)
from mr_suspension_env.dampers.base import DamperModel
from mr_suspension_env.dampers.forms import compiled_form, make_damper, register_compiled_form
from mr_suspension_env.dampers.linear import LinearDamper
from mr_suspension_env.dampers.lugre import LuGreDamper, LuGreFileError
from mr_suspension_env.dampers.motion import relative_error, sinusoid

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
    "make_damper",
    "register_compiled_form",
    "relative_error",
    "sinusoid",
]
