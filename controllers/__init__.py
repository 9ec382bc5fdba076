"""Classical suspension controllers with the Stable-Baselines3 ``predict()`` interface.

Build one for an environment, then drive it::

    env = gym.make("MRQuarterCar-v0", observation="full")
    controller = Skyhook(env)
    action, _ = controller.predict(obs)

Every controller works on one observation or a batch (a vector environment's), and says
which quantities it needs (:attr:`Controller.needs`); built for an observation mode that
lacks them, it raises and names the modes that have them. On the half and full car
(``MRHalfCar-v0``, ``MRFullCar-v0``): :class:`PerCorner` runs a quarter-car law on each
corner, :class:`BodyLQR` the LQR of the whole linear body, :class:`BodyMPC` its MPC (with
road preview at every wheel, or the front wheels' road for the rear), :class:`BodyNMPC` the
nonlinear MPC of every damper on the engine's body model. :class:`NMPC` plans on the quarter
car's own nonlinear model.
"""

from mr_suspension_env.controllers.base import Controller, Readings, env_config
from mr_suspension_env.controllers.body_mpc import BodyMPC
from mr_suspension_env.controllers.body_nmpc import BodyNMPC
from mr_suspension_env.controllers.corners import BodyLQR, PerCorner
from mr_suspension_env.controllers.lqr import LQR
from mr_suspension_env.controllers.mpc import MPC
from mr_suspension_env.controllers.nmpc import NMPC
from mr_suspension_env.controllers.semi_active import (
    ADD,
    SHADD,
    Constant,
    Groundhook,
    HybridSkyGround,
    Skyhook,
    SkyhookOnOff,
)

__all__ = [
    "ADD",
    "LQR",
    "MPC",
    "NMPC",
    "SHADD",
    "BodyLQR",
    "BodyMPC",
    "BodyNMPC",
    "Constant",
    "Controller",
    "Groundhook",
    "HybridSkyGround",
    "PerCorner",
    "Readings",
    "Skyhook",
    "SkyhookOnOff",
    "env_config",
]
