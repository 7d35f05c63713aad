"""`gull sweep --grid NAME=A:B:N --fixed NAME=V`: the parameters a sweep may vary, and their parsing.

Every parameter of the model (the paper's coefficients, Table 1, the start state) and of the fit's
wind model (:data:`gull_env.fit.model.WIND_MODELS`: a steady headwind and a 1 - cos gust) can be an
axis of the grid or be fixed. ``cl_max`` and ``cd_max`` are the *lane* parameters: the trajectories of
one combination of the others share their drive and run side by side in the kernel's SIMD lanes.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass

import numpy as np

from ..core.params import _UPPER_BOUNDS

__all__ = ["PARAMETERS", "LANE_NAMES", "DRIVE_NAMES", "Axis", "parse_grid", "parse_fixed", "check_value"]

_HALF_PI = 0.5 * math.pi
#: (unit, lower, upper, lower open?, meaning) of every parameter a sweep may vary
PARAMETERS: dict[str, tuple[str, float | None, float | None, bool, str]] = {
    "cl_max": ("", 0.0, None, False, "the paper's C_l_max (default 2.25)"),
    "cd_max": ("", 0.0, None, False, "the paper's C_d_max (default 1.25)"),
    "cd0": ("", 0.0, None, False, "parasitic drag added to C_d (default 0)"),
    "alpha_stall_rad": ("rad", 0.0, _HALF_PI, True, "stall angle of the paper's C_l (default pi/8)"),
    "headwind_mps": ("m/s", -100.0, 100.0, False, "steady headwind, w_x' = -headwind (default 0)"),
    "gust_mps": ("m/s", -100.0, 100.0, False, "peak of the 1 - cos gust (default 0)"),
    "gust_time_s": ("s", None, None, False, "time of the gust's peak on the flight's clock"),
    "gust_length_s": ("s", 0.0, None, True, "the gust's length"),
    "x0_m": ("m", None, None, False, "start x' (default: the flight's first frame)"),
    "z0_m": ("m", None, None, False, "start z (default: the flight's first frame)"),
    "v0x_mps": ("m/s", -100.0, 100.0, False, "start v_x' (default: as gull reproduce)"),
    "v0z_mps": ("m/s", -100.0, 100.0, False, "start v_z (default: as gull reproduce)"),
    "wing_area_m2": ("m^2", 0.0, _UPPER_BOUNDS["wing_area_m2"], True, "wing area S (Table 1)"),
    "mass_kg": ("kg", 0.0, _UPPER_BOUNDS["mass_kg"], True, "mass M (Table 1)"),
    "rho_kgpm3": ("kg/m^3", 0.0, _UPPER_BOUNDS["rho_kgpm3"], True, "air density rho (Table 1)"),
    "g_mps2": ("m/s^2", 0.0, _UPPER_BOUNDS["g_mps2"], True, "gravity g (Table 1)"),
}
#: the parameters that run in the kernel's lanes (the model is linear in them)
LANE_NAMES = ("cl_max", "cd_max")
#: the parameters that change the drive (alpha_air, C_l / C_d shapes, wind) of a trajectory
DRIVE_NAMES = ("alpha_stall_rad", "headwind_mps", "gust_mps", "gust_time_s", "gust_length_s")


@dataclass(frozen=True)
class Axis:
    """One axis of the grid: a parameter and its values, in the order given."""

    name: str
    values: np.ndarray

    @property
    def size(self) -> int:
        return int(self.values.size)


def _known(name: str, where: str) -> str:
    if name in PARAMETERS:
        return name
    close = difflib.get_close_matches(name, PARAMETERS, n=1)
    hint = f"did you mean {close[0]!r}? " if close else ""
    raise ValueError(f"{where}: unknown parameter {name!r}; {hint}choose from {', '.join(PARAMETERS)}")


def check_value(name: str, value: float, where: str) -> float:
    """``value`` of parameter ``name`` checked against its range; ValueError naming ``where``."""
    unit, lo, hi, lo_open, _ = PARAMETERS[name]
    v = float(value)
    below = lo is not None and (v <= lo if lo_open else v < lo)
    if not math.isfinite(v) or below or (hi is not None and v > hi):
        left = "(" if lo_open else "["
        rng = f"{left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]"
        raise ValueError(f"{where}: {name} must be finite and in {rng} {unit}".rstrip() + f", got {v:g}")
    return v


def _number(text: str, where: str, what: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{where}: {what} {text.strip()!r} is not a number") from None


def _axis_values(spec: str, where: str) -> np.ndarray:
    """``A:B:N`` as N evenly spaced values from A to B (numpy.linspace), or ``V1,V2,...`` as listed."""
    if "," in spec or ":" not in spec:
        return np.array([_number(p, where, "value") for p in spec.split(",")], dtype=np.float64)
    parts = spec.split(":")
    if len(parts) != 3:
        raise ValueError(f"{where}: expected NAME=A:B:N (N values from A to B) or NAME=V1,V2,...")
    a, b = (_number(p, where, w) for p, w in zip(parts[:2], ("start", "stop"), strict=True))
    try:
        n = int(parts[2])
    except ValueError:
        raise ValueError(f"{where}: the count N {parts[2].strip()!r} is not an integer") from None
    if n < 1:
        raise ValueError(f"{where}: the count N must be >= 1, got {n}")
    if n == 1 and a != b:
        raise ValueError(f"{where}: one value (N = 1) needs A = B, got {a:g} and {b:g}")
    return np.linspace(a, b, n)


def _split(text: str, option: str, form: str) -> tuple[str, str, str]:
    name, eq, rest = str(text).partition("=")
    where = f"{option} {text}"
    if not eq or not name.strip() or not rest.strip():
        raise ValueError(f"{where}: expected {form}")
    return name.strip(), rest, where


def parse_grid(items) -> list[Axis]:
    """``--grid NAME=A:B:N`` strings as axes, in the order given; ValueError naming the argument for an
    unknown name (with the closest one), a non-numeric value, N < 1, a value out of range or a repeat."""
    axes: list[Axis] = []
    for text in items or ():
        name, spec, where = _split(text, "--grid", "NAME=A:B:N, e.g. cl_max=0:10:41")
        name = _known(name, where)
        if any(a.name == name for a in axes):
            raise ValueError(f"{where}: {name} is already an axis of the grid (one --grid per parameter)")
        values = _axis_values(spec, where)
        for v in values:
            check_value(name, v, where)
        if np.unique(values).size != values.size:
            raise ValueError(f"{where}: the values of {name} repeat")
        axes.append(Axis(name, values))
    if not axes:
        raise ValueError("--grid: give at least one axis, e.g. --grid cl_max=0:10:41 --grid cd_max=0:10:41")
    return axes


def parse_fixed(items, axes: list[Axis], option: str = "--fixed") -> dict[str, float]:
    """``--fixed NAME=V`` strings as {name: value}; ValueError naming the argument (also for a parameter
    that is an axis, or fixed twice)."""
    out: dict[str, float] = {}
    for text in items or ():
        name, spec, where = _split(text, option, "NAME=V, e.g. gust_time_s=0.9")
        name = _known(name, where)
        if any(a.name == name for a in axes):
            raise ValueError(f"{where}: {name} is an axis of the grid (--grid); it cannot also be fixed")
        if name in out:
            raise ValueError(f"{where}: {name} is fixed twice")
        out[name] = check_value(name, _number(spec, where, "value"), where)
    return out
