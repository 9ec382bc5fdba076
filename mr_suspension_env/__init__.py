"""mr-suspension-env: a benchmark for semi-active suspension control with an MR damper.

Importing the package registers ``MRQuarterCar-v0``, ``MRHalfCar-v0`` and ``MRFullCar-v0``
with Gymnasium (single and vector entry points); :mod:`mr_suspension_env.fingerprint` holds
the physics fingerprint of each. The damper models of Imaduddin et al. (2017) live in
:mod:`mr_suspension_env.dampers`.
"""

from gymnasium.envs.registration import register, registry

from mr_suspension_env.base.version import package_version
from mr_suspension_env.dampers import (
    AnfisDamper,
    DamperModel,
    LinearDamper,
    LuGreDamper,
    make_damper,
)
from mr_suspension_env.engine.rig import drive
from mr_suspension_env.roads import ISO8608Road, make_road
from mr_suspension_env.vehicle import QuarterCarParams, linear_state_space

__version__ = package_version()  # one source: the package's metadata (pyproject.toml)

ENV_ID = "MRQuarterCar-v0"
if ENV_ID not in registry:
    register(
        id=ENV_ID,
        entry_point="mr_suspension_env.envs.quarter_car:MRQuarterCarEnv",
        vector_entry_point="mr_suspension_env.envs.vector:MRQuarterCarVectorEnv",
    )
#: The half and the full car (mr_suspension_env.envs.body_car).
HALF_CAR_ID, FULL_CAR_ID = "MRHalfCar-v0", "MRFullCar-v0"
for _id, _kind in ((HALF_CAR_ID, "Half"), (FULL_CAR_ID, "Full")):
    if _id not in registry:
        register(
            id=_id,
            entry_point=f"mr_suspension_env.envs.body_car:MR{_kind}CarEnv",
            vector_entry_point=f"mr_suspension_env.envs.body_car:MR{_kind}CarVectorEnv",
        )

__all__ = [
    "ENV_ID",
    "FULL_CAR_ID",
    "HALF_CAR_ID",
    "AnfisDamper",
    "DamperModel",
    "ISO8608Road",
    "LinearDamper",
    "LuGreDamper",
    "QuarterCarParams",
    "__version__",
    "drive",
    "linear_state_space",
    "make_damper",
    "make_road",
]
