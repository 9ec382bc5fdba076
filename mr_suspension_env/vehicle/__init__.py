"""The vehicles: parameter records and equations of motion.

* :mod:`~mr_suspension_env.vehicle.quarter_car`: :class:`QuarterCarParams`, the named vehicles,
  the numpy evaluation of the equations and the linear model for python-control.
* :mod:`~mr_suspension_env.vehicle.equations`: the quarter car's equations of motion as
  compiled scalar functions, the one definition every path runs, and the packing of the
  vehicle's parameter block.
* :mod:`~mr_suspension_env.vehicle.half_car` and :mod:`~mr_suspension_env.vehicle.full_car`:
  the half and the full car's parameters and linear models, built by
  :mod:`~mr_suspension_env.vehicle.corners` (a rigid body on suspended corners): the first
  linear models; :mod:`~mr_suspension_env.vehicle.body` their nonlinear equations, compiled
  (the environments ``MRHalfCar-v0``, ``MRFullCar-v0``).
"""

from mr_suspension_env.vehicle.quarter_car import (
    VEHICLES,
    Forces,
    QuarterCarParams,
    evaluate,
    linear_state_space,
    make_vehicle,
)

__all__ = [
    "VEHICLES",
    "Forces",
    "QuarterCarParams",
    "evaluate",
    "linear_state_space",
    "make_vehicle",
]
