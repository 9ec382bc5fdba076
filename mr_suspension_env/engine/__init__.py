"""The simulation engine: one compiled definition of the physics for every path.

It composes the components (vehicle, damper, road, metrics, sensors) into the one control
period the environments step, and runs their compiled functions for the numpy interfaces.

* :mod:`~mr_suspension_env.engine.observe`: the named quantities every observation, reward term
  and info value is drawn from.
* :mod:`~mr_suspension_env.engine.outputs`: the observation, reward and info tables and the
  output row's columns.
* :mod:`~mr_suspension_env.engine.period`: one control period (coil lag, RK4, metric samples),
  the only integrator, and :mod:`~mr_suspension_env.engine.rk4` the Runge-Kutta method it
  shares with the rig.
* :mod:`~mr_suspension_env.engine.params`: packs an environment configuration into the vector.
* :mod:`~mr_suspension_env.engine.kernels`: the compiled entry points for one damper model
  (:mod:`~mr_suspension_env.engine.kernel_template`), in a cache keyed on the sources they
  compile.
* :mod:`~mr_suspension_env.engine.rig`: a damper along a prescribed motion (the test machine).
* :mod:`~mr_suspension_env.engine.inverse`: the coil current that gives a desired force.
"""

#: Internal: the environments, controllers and the rig are the public ways into the engine.
__all__: list[str] = []
