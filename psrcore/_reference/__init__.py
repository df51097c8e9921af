"""Plain reference implementations that the tests and benchmarks check the fast code against.

Each module is named by what it checks, shares as little code as it can with it, and is not
part of the public API:

* :mod:`~psrcore._reference.dense_hsepsr`: the HSE-PSR of :mod:`psrcore.hsepsr` with full Gram
  matrices and the equations of paper 001 as printed;
* :mod:`~psrcore._reference.mi_planner`: the action values of
  :class:`psrcore.planning.belief.MIPlanner` by loops over states and one table per action.
"""
