"""The outputs of `gull sweep`: a labelled N-D xarray Dataset as NetCDF, a CSV when 2-D, a summary.

- ``sweep.nc``: NetCDF 3 (xarray, scipy's writer), one dimension per axis with its values as the
  coordinate; the variables ``pattern`` (int8 codes with CF ``flag_values`` / ``flag_meanings``),
  ``J_m``, ``misfit_rms_m``, ``x_end_m``, ``z_end_m``, ``vx_end_mps``, ``vz_end_mps``; every fixed
  parameter and the flight as attributes;
- ``sweep.csv``: only for a 2-D grid, one row per point: the two axes, then the outputs (full precision);
- ``sweep.json``: strict JSON: the axes, the fixed values, the flight, the pattern counts, the least J
  and misfit, the run (scheduler, chunks, timings).

``xarray`` is in the optional extra ``[cluster]`` (imported when writing or reading a dataset).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..core.checks import import_extra
from ..core.outputs import dumps_json, staged_dir
from .sweep_nd import OUTPUT_VARS, PATTERN_LABELS, SweepND

__all__ = ["to_dataset", "write_outputs", "open_sweep", "OUTPUT_FILES", "summary"]

#: the files `gull sweep` writes (and `gull sweep plot` adds): what --force may replace
OUTPUT_FILES = ("sweep.nc", "sweep.csv", "sweep.json", "slice_*.png")
_LONG = {
    "J_m": "the paper's J: sum over frames of |z_data - z_model| at the model's nearest x'",
    "misfit_rms_m": "time-aligned RMS of x' and z, model minus data, at the frames inside the span",
    "x_end_m": "x' at the end of the span",
    "z_end_m": "z at the end of the span",
    "vx_end_mps": "v_x' at the end of the span",
    "vz_end_mps": "v_z at the end of the span",
}


def _xarray():
    return import_extra("xarray", "cluster", "gull sweep's NetCDF dataset (sweep.nc)")


def _flight_attrs(result: SweepND) -> dict:
    inp = result.inputs
    return {
        "flight": inp.source,
        "flight_is_reconstruction": int(inp.is_reconstruction),
        "dt_s": inp.dt_s,
        "duration_s": inp.duration_s,
        "n_steps": inp.n_steps,
        "n_misfit_frames": inp.n_misfit_frames,
    }


def to_dataset(result: SweepND):
    """The sweep as an ``xarray.Dataset`` (see the module docstring)."""
    xr = _xarray()
    dims = [a.name for a in result.axes]
    codes = np.arange(len(PATTERN_LABELS), dtype=np.int8)
    data = {
        "pattern": (
            dims,
            result.pattern_code,
            {"flag_values": codes, "flag_meanings": " ".join(PATTERN_LABELS), "long_name": "pattern class"},
        )
    }
    for name, unit in OUTPUT_VARS.items():
        data[name] = (dims, result.values[name], {"units": unit, "long_name": _LONG[name]})
    coords = {a.name: (a.name, a.values) for a in result.axes}
    attrs = {
        "title": "gull sweep: the paper's model over a grid of model and wind parameters",
        **_flight_attrs(result),
        **{f"fixed_{k}": float(v) for k, v in result.fixed.items()},
        "note": "alpha_air = the file's alpha turned by the wind (gull_env/scale/drive.py); "
        + ("the flight is a reconstruction, not measured data" if result.inputs.is_reconstruction else ""),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _plain(v: float):
    return float(v) if np.isfinite(v) else None


def summary(result: SweepND) -> dict:
    """sweep.json's content (strict JSON: a value that is not finite is null)."""
    n_bad = int(np.sum(result.pattern_code == PATTERN_LABELS.index("not_finite")))
    return {
        "axes": {a.name: [float(v) for v in a.values] for a in result.axes},
        "fixed": {k: float(v) for k, v in result.fixed.items()},
        "flight": {**_flight_attrs(result), "flight_is_reconstruction": result.inputs.is_reconstruction},
        "n_points": int(np.prod(result.shape, dtype=np.int64)),
        "pattern_counts": result.pattern_counts(),
        "n_not_finite": n_bad,
        "best_J": {k: _plain(v) for k, v in result.best("J_m").items()},
        "best_misfit": {k: _plain(v) for k, v in result.best("misfit_rms_m").items()},
        "run": {k: (v if isinstance(v, (str, int)) else _plain(v)) for k, v in result.run.items()},
    }


def _write_csv(path: Path, result: SweepND) -> None:
    a, b = result.axes
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow([a.name, b.name, "pattern", *OUTPUT_VARS])
        for i, va in enumerate(a.values):
            for j, vb in enumerate(b.values):
                row = [repr(float(va)), repr(float(vb)), PATTERN_LABELS[result.pattern_code[i, j]]]
                w.writerow(row + [repr(float(result.values[n][i, j])) for n in OUTPUT_VARS])


def write_outputs(out, result: SweepND, *, force: bool = False) -> Path:
    """sweep.nc, sweep.csv (2-D) and sweep.json into ``out``, whole or not at all."""
    out = Path(out)
    ds = to_dataset(result)
    with staged_dir(out, force=force, where=f"--out {out}", names=OUTPUT_FILES) as tmp:
        ds.to_netcdf(tmp / "sweep.nc", engine="scipy")
        if len(result.axes) == 2:
            _write_csv(tmp / "sweep.csv", result)
        (tmp / "sweep.json").write_text(dumps_json(summary(result), source="sweep.json"), encoding="utf-8")
    return out


def open_sweep(out):
    """The Dataset of a `gull sweep` output directory (its ``sweep.nc``), loaded into memory."""
    xr = _xarray()
    path = Path(out) / "sweep.nc"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no sweep.nc (is {out} the --out of a gull sweep?)")
    with xr.open_dataset(path, engine="scipy") as ds:
        return ds.load()
