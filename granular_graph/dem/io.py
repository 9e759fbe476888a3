"""Writing DEM results to netCDF (classic format, through scipy: no extra dependency).

Layout: dimensions ``bead``, ``probe``, ``sample``, ``energy_sample``; variables
``peak_force`` (N) and ``peak_time`` (s) per bead (NaN where no pulse was
detected), ``bead_x``/``bead_y`` (m), ``bead_label`` (text), ``probe_bead``,
``probe_time`` (s), ``probe_force`` (N, sample x probe), ``energy_time`` (s),
``energy`` (J); global attributes ``dt``, ``steps``, ``t_end``,
``integrator``, ``wall_time_s``, ``bead_steps_per_s``, ``dem_mode`` (3d or 2d).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.io import netcdf_file

from ..errors import GranularGraphError

__all__ = ["write_netcdf", "read_netcdf"]


def _label(lab) -> str:
    if lab[0] == "node":
        return f"node {lab[1]}"
    if lab[0] == "chain":
        return f"chain {lab[1][0]}->{lab[1][1]} #{lab[2] + 1}"
    return " ".join(str(x) for x in lab)


def write_netcdf(result, path) -> None:
    """Write ``result`` (a DemResult) to ``path`` (.nc)."""
    p = Path(path)
    if p.suffix.lower() not in (".nc", ".cdf", ".netcdf"):
        raise GranularGraphError(f"--out {path}: give a netCDF file name ending in .nc")
    labels = [_label(lab) for lab in result.model.labels]
    width = max(1, max(len(s) for s in labels))
    try:
        f = netcdf_file(str(p), "w", version=2)
    except OSError as exc:
        raise GranularGraphError(f"--out {path}: {exc.strerror or exc}") from None
    with f:
        n = result.model.n_beads
        f.createDimension("bead", n)
        f.createDimension("label_len", width)
        f.createDimension("probe", max(1, len(result.probe_beads)))
        f.createDimension("sample", max(1, len(result.probe_t)))
        f.createDimension("energy_sample", len(result.energy))
        for name, data, unit in (("peak_force", result.peak_force, "N"), ("peak_time", result.peak_time, "s"),
                                 ("bead_x", result.model.pos[:, 0], "m"), ("bead_y", result.model.pos[:, 1], "m")):
            var = f.createVariable(name, "d", ("bead",))
            var[:] = data
            var.units = unit
        lab = f.createVariable("bead_label", "c", ("bead", "label_len"))
        lab[:] = np.array([list(s.ljust(width)) for s in labels], dtype="S1")
        pb = f.createVariable("probe_bead", "i", ("probe",))
        pb[:] = result.probe_beads if len(result.probe_beads) else [-1]
        pt = f.createVariable("probe_time", "d", ("sample",))
        pt[:] = result.probe_t if len(result.probe_t) else [np.nan]
        pt.units = "s"
        pf = f.createVariable("probe_force", "d", ("sample", "probe"))
        if result.probe_force.size:
            pf[:] = result.probe_force
        else:
            pf[:] = np.full((1, 1), np.nan)
        pf.units = "N"
        et = f.createVariable("energy_time", "d", ("energy_sample",))
        et[:] = result.energy_t
        et.units = "s"
        en = f.createVariable("energy", "d", ("energy_sample",))
        en[:] = result.energy
        en.units = "J"
        f.dt = result.dt
        f.steps = result.steps
        f.t_end = result.t_end
        f.dem_mode = result.model.mode  # not "mode": that is netcdf_file's own read/write flag
        f.integrator = result.integrator
        f.wall_time_s = result.wall_time_s
        f.bead_steps_per_s = result.bead_steps_per_s


def read_netcdf(path) -> dict:
    """Read a file written by :func:`write_netcdf` back into a dict of arrays and attributes."""
    with netcdf_file(str(path), "r", mmap=False) as f:
        out = {k: np.array(v[:]) for k, v in f.variables.items() if k != "bead_label"}
        out["bead_label"] = [b"".join(row).decode().rstrip() for row in f.variables["bead_label"][:]]
        out.update({k: (v.decode() if isinstance(v, bytes) else v) for k, v in f._attributes.items()})
    return out
