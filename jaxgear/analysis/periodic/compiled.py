"""The periodic-problem interface as compiled programs: one ``eqx.filter_jit`` program per
problem structure (the problem's static fields and array shapes), shared by every solver.

Each wraps one method of :class:`jaxgear.analysis.periodic.problem.AbstractPeriodicProblem`;
the solvers (:mod:`.newton`, :mod:`.orbit`, :mod:`.continuation`, :mod:`.folds`) call these
instead of the methods, so that a continuation compiles each program once.
"""

from __future__ import annotations

import equinox as eqx


@eqx.filter_jit
def _linearise(problem, u, lam):
    """(F, dF/du, dF/dlam, monodromy) at (u, lam): what each continuation step evaluates."""
    return problem.linearise_with_monodromy(u, lam)


@eqx.filter_jit
def _jacobian(problem, u, lam):
    """(F, dF/du) at (u, lam): a Newton step at a fixed parameter value."""
    r, fu, _ = problem.linearise(u, lam)[:3]
    return r, fu


@eqx.filter_jit
def _residual(problem, u, lam):
    return problem.residual(u, lam)


@eqx.filter_jit
def _rms(problem, u, lam):
    return problem.rms(u, lam)


@eqx.filter_jit
def _margins(problem, u, lam):
    return problem.boundary_margins(u, lam)


@eqx.filter_jit
def _state(problem, u, lam):
    return problem.state(u, lam)


@eqx.filter_jit
def _from_state(problem, y0, lam):
    return problem.from_state(y0, lam)


@eqx.filter_jit
def _one_period(problem, y0, lam):
    """(unknowns of the pass or None, the state one period later): one pass of the RK4 map."""
    return problem.one_period(y0, lam)
