"""The bottom layer: what every other part of the package builds on, importing nothing of it.

* :mod:`~mr_suspension_env.base.jit`: the numba decorators of the compiled functions.
* :mod:`~mr_suspension_env.base.records`: the named columns of the arrays the compiled core
  works on (parameter vector, car state, episode metrics, keys), declared once.
* :mod:`~mr_suspension_env.base.random`: counter-based normal pairs (roads, sensor noise).
* :mod:`~mr_suspension_env.base.resolver`: components by short name or as instances.
* :mod:`~mr_suspension_env.base.arguments`: argparse types of the command-line tools.
"""

#: Internal: the modules here may change in any release; nothing is public.
__all__: list[str] = []
