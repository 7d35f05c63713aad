"""Lift and drag coefficient models C_l(alpha), C_d(alpha).

Two models share one numba kernel, :func:`coefficients_kernel`, which every
integrator of the package calls (single env, vector env, replay, sweep):

* ``"paper"`` -- our reading of the paper's Fig. 5 (the figure itself is not in
  the published text). With the stall angle alpha_s = pi/8 and a = |alpha|::

      C_l = C_l_max * a / alpha_s                       for 0 <= a <= alpha_s
      C_l = C_l_max * (pi/2 - a) / (pi/2 - alpha_s)     for alpha_s < a <= pi/2
      C_d = C_d_max * a / (pi/2)                        for 0 <= a <= pi/2

  extended to every real alpha by flat-plate symmetry: alpha is wrapped into
  (-pi, pi], C_l(-alpha) = -C_l(alpha), C_d(-alpha) = C_d(alpha) and, for
  pi/2 < a <= pi, C_l(a) = -C_l(pi - a), C_d(a) = C_d(pi - a). Both are
  continuous and finite everywhere.
* ``"flat_plate"`` -- C_l = 2 sin(alpha) cos(alpha), C_d = 2 sin^2(alpha), the
  flat-plate model of Cory & Tedrake's perching glider.

Both accept a parasitic drag ``cd0`` added to C_d (0 by default, as in the
two-parameter paper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .checks import check_number
from .constants import ALPHA_STALL_RAD, PAPER_FIT
from .jit import njit

__all__ = [
    "PAPER",
    "FLAT_PLATE",
    "PaperCoefficients",
    "FlatPlateCoefficients",
    "make_coefficients",
    "coefficients_kernel",
    "wrap_angle",
]

PAPER = 0
FLAT_PLATE = 1
_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi


@njit(cache=True)
def wrap_angle(a):
    """Wrap an angle [rad] into (-pi, pi]."""
    return a - _TWO_PI * math.ceil((a - math.pi) / _TWO_PI)


@njit(cache=True)
def coefficients_kernel(model, alpha, cl_max, cd_max, alpha_s, cd0):
    """(C_l, C_d) of model ``model`` (PAPER or FLAT_PLATE) at ``alpha`` [rad]."""
    a = wrap_angle(alpha)
    if model == FLAT_PLATE:
        s = math.sin(a)
        return 2.0 * s * math.cos(a), 2.0 * s * s + cd0
    sign = 1.0 if a >= 0.0 else -1.0
    m = abs(a)
    if m > _HALF_PI:  # back side of the plate: mirror about pi/2
        m = math.pi - m
        sign = -sign
    cl = cl_max * min(m / alpha_s, (_HALF_PI - m) / (_HALF_PI - alpha_s))
    cd = cd_max * m / _HALF_PI + cd0
    return sign * cl, cd


@njit(cache=True)
def _coefficients_array(model, alpha, cl_max, cd_max, alpha_s, cd0, cl_out, cd_out):
    for i in range(alpha.size):
        cl_out[i], cd_out[i] = coefficients_kernel(model, alpha[i], cl_max, cd_max, alpha_s, cd0)


def _check_number(owner: str, name: str, value, *, positive: bool = False) -> float:
    return check_number(name, value, lo=0.0, lo_open=positive, owner=owner)


class _Coefficients:
    def as_tuple(self) -> tuple[int, float, float, float, float]:
        """Arguments of :func:`coefficients_kernel` after ``alpha``."""
        raise NotImplementedError

    def cl_cd(self, alpha):
        """(C_l, C_d) at ``alpha`` [rad]; scalars or arrays of any shape."""
        a = np.asarray(alpha, dtype=np.float64)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{type(self).__name__}.cl_cd: alpha must be finite")
        cl = np.empty(a.size)
        cd = np.empty(a.size)
        model, cl_max, cd_max, alpha_s, cd0 = self.as_tuple()
        _coefficients_array(model, a.ravel(), cl_max, cd_max, alpha_s, cd0, cl, cd)
        if a.ndim == 0:
            return float(cl[0]), float(cd[0])
        return cl.reshape(a.shape), cd.reshape(a.shape)

    def cl(self, alpha):
        return self.cl_cd(alpha)[0]

    def cd(self, alpha):
        return self.cl_cd(alpha)[1]


@dataclass(frozen=True)
class PaperCoefficients(_Coefficients):
    """Piecewise-linear C_l, C_d of the paper (see module docstring)."""

    cl_max: float = PAPER_FIT[0]
    cd_max: float = PAPER_FIT[1]
    alpha_stall_rad: float = ALPHA_STALL_RAD
    cd0: float = 0.0

    def __post_init__(self) -> None:
        owner = "PaperCoefficients"
        object.__setattr__(self, "cl_max", _check_number(owner, "cl_max", self.cl_max))
        object.__setattr__(self, "cd_max", _check_number(owner, "cd_max", self.cd_max))
        object.__setattr__(self, "cd0", _check_number(owner, "cd0", self.cd0))
        a_s = _check_number(owner, "alpha_stall_rad", self.alpha_stall_rad, positive=True)
        if not a_s < _HALF_PI:
            raise ValueError(f"{owner}: alpha_stall_rad must lie in (0, pi/2), got {a_s!r}")
        object.__setattr__(self, "alpha_stall_rad", a_s)

    def as_tuple(self):
        return (PAPER, self.cl_max, self.cd_max, self.alpha_stall_rad, self.cd0)


@dataclass(frozen=True)
class FlatPlateCoefficients(_Coefficients):
    """Flat plate: C_l = 2 sin a cos a, C_d = 2 sin^2 a + cd0."""

    cd0: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "cd0", _check_number("FlatPlateCoefficients", "cd0", self.cd0))

    def as_tuple(self):
        return (FLAT_PLATE, 0.0, 0.0, ALPHA_STALL_RAD, self.cd0)


def make_coefficients(
    model="paper", cl_max=PAPER_FIT[0], cd_max=PAPER_FIT[1], cd0=0.0, *, arg="coefficients"
):
    """Build a coefficient model from its name ("paper" or "flat_plate")."""
    if isinstance(model, _Coefficients):
        return model
    if model == "paper":
        return PaperCoefficients(cl_max=cl_max, cd_max=cd_max, cd0=cd0)
    if model == "flat_plate":
        return FlatPlateCoefficients(cd0=cd0)
    raise ValueError(f"{arg} must be 'paper' or 'flat_plate', got {model!r}")
