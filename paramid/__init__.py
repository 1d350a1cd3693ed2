"""Equation-error identification of mass, damping and stiffness matrices (eqs. 58-59),
SEREP expansion of partially measured shapes, and the error measure EF (eq. 62)."""

from .equation_error import EquationError, ParamIdError, check_system, undamped_eigenvalues
from .errors import ef
from .expansion import guyan, informative_dofs, serep

__all__ = ["EquationError", "ParamIdError", "check_system", "ef", "guyan", "informative_dofs",
           "serep", "undamped_eigenvalues"]
