"""The simulation core: one compiled definition of the physics for every path.

* :mod:`~mr_suspension_env.core.layout`: the named columns of the parameter vector, the car
  state and the per-car work row, declared once.
* :mod:`~mr_suspension_env.core.car`: the quarter car's equations of motion.
* :mod:`~mr_suspension_env.core.observe`: the named quantities every observation, reward term
  and info value is drawn from.
* :mod:`~mr_suspension_env.core.period`: one control period (coil lag, RK4, metric samples),
  the only integrator.
* :mod:`~mr_suspension_env.core.params`: packs an environment configuration into the vector.
* :mod:`~mr_suspension_env.core.kernels`: the compiled entry points for one damper model, in a
  cache keyed on the sources they compile.

Importing this package imports nothing else of the library.
"""
