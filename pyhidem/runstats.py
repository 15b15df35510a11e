"""Figure-3 statistics of a run folder: fragments, keels, strain changes,
the fracture pattern's spectrum and the damage map at one dumped step.

:func:`run_statistics` reads the folder (data file, break log, dumps,
``run.json``) and hands plain arrays to :mod:`pyhidem.fragments`, which knows
nothing of run folders.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .folder import RunFolder
from .fragments import (
    Grid2D,
    StrainField,
    _finite_scalar,
    cell_strain,
    common_positions,
    damage_map,
    density_map,
    fragment_area,
    fragment_sizes,
    ice_draft_map,
    keel_depths,
    radial_power_spectrum,
    strain_changes,
)

__all__ = ["RunStatistics", "run_statistics"]


@dataclass
class RunStatistics:
    """Figure-3 statistics of one run (all lengths m, times s).

    Attributes
    ----------
    step, time : int, float
        Snapshot analysed (end of the strain window), step and s.
    step0, time0 : int, float
        Start of the strain window.
    damage : float
        Intact fraction of all beams at ``step``, the beams left out of the
        data file (porosity) counted as broken (as the decks' ``v_damage``).
    sizes : ndarray
        Fragment sizes, particles (largest first).
    areas : ndarray
        Fragment areas, m^2 (:func:`fragment_area`).
    keels : ndarray
        Keel depths below the level ice, m.
    level_draft : float
        Level-ice draft used, m.
    strain : StrainField
    dstrain : ndarray
        Per-cell largest shear strain change over the window (dimensionless).
    k, P : ndarray
        Spectrum of the broken-beam density (rad/m, 1/m^2).
    grid : Grid2D
        Grid of the maps.
    damage_map : ndarray
    info : dict
        d0 (m), thickness (m), dt (s), cell (m), files used.
    """

    step: int
    time: float
    step0: int
    time0: float
    damage: float
    sizes: np.ndarray
    areas: np.ndarray
    keels: np.ndarray
    level_draft: float
    strain: StrainField
    dstrain: np.ndarray
    k: np.ndarray
    P: np.ndarray
    grid: Grid2D
    damage_map: np.ndarray
    info: dict


def run_statistics(
    run_dir,
    *,
    step: int | None = None,
    window: float = 30.0,
    cell: float | None = None,
    keel_cell: float | None = None,
    keel_threshold: float = 0.0,
    data_file: str = RunFolder.DATA,
    break_log: str = RunFolder.BREAKS,
) -> RunStatistics:
    """Compute the Figure-3 statistics of a pyhidem run folder.

    Parameters
    ----------
    run_dir : str or Path
        Folder with the data file, break log, ``dumps/atoms.*.txt`` and
        (for ``dt``) ``run.json``.
    step : int, optional
        Dump step to analyse; default the last dump.
    window : float
        Strain window, s: the start snapshot is the dump nearest to
        ``time - window`` (the first dump if the run is shorter).
    cell : float, optional
        Grid cell for strain, damage and spectrum maps, m; default ``2 d0``.
    keel_cell : float, optional
        Grid cell for the draft map, m; default ``d0``.
    keel_threshold : float
        Keel threshold below the level ice, m.
    data_file, break_log : str
        File names inside ``run_dir``.

    Returns
    -------
    RunStatistics
    """
    from .datafile import read_data
    from .dumps import dump_files, dump_step, intact_mask, read_break_log, read_dump

    rd = Path(run_dir)
    if not rd.is_dir():
        raise ValueError(f"run_dir: no such folder {str(rd)!r}")
    data = read_data(rd / data_file)
    breaks = read_break_log(rd / break_log)
    d0 = float(data.meta.get("d0", float(np.median(data.diameter))))
    dt = _time_step(rd, breaks)
    thickness = _thickness(rd, data, d0)
    files = dump_files(rd)
    i0, i1, t1 = _window(np.array([dump_step(f) for f in files]), dt, step, window)
    f1 = read_dump(files[i1])
    f0 = read_dump(files[i0])
    cell = 2.0 * d0 if cell is None else _finite_scalar("cell", cell, positive=True)
    keel_cell = d0 if keel_cell is None else _finite_scalar("keel_cell", keel_cell, positive=True)

    ok = intact_mask(data.bonds, breaks, step=int(f1.step))
    # beams left out of the data file (porosity) count as broken, as in the decks
    n_full = len(data.bonds) + data.n_bonds_left_out
    sizes = fragment_sizes(data.bonds[ok], f1.ids)
    areas = fragment_area(sizes, d0, thickness)

    pos1 = f1.positions
    kgrid = Grid2D.covering(pos1, keel_cell)
    draft = ice_draft_map(pos1, 0.5 * d0, kgrid)
    fin = draft[np.isfinite(draft)]
    level = float(np.median(fin)) if fin.size else float("nan")
    keels = keel_depths(draft, level, threshold=keel_threshold)

    _, p0, p1 = common_positions(f0.ids, f0.positions, f1.ids, pos1)
    grid = Grid2D.covering(np.vstack([data.positions[:, :2], p0[:, :2], p1[:, :2]]), cell)
    strain = cell_strain(p0, p1, grid)
    dstrain = strain_changes(strain, "shear")

    sel = breaks["step"] <= f1.step
    dens = density_map(breaks["x"][sel], breaks["y"][sel], grid)
    k, P = radial_power_spectrum(dens, grid.dx, grid.dy) if min(grid.shape) >= 4 else (np.zeros(0), np.zeros(0))
    dmap = damage_map(pos1, f1.ids, data.bonds, ok, grid)
    return RunStatistics(
        step=int(f1.step),
        time=float(t1),
        step0=int(f0.step),
        time0=float(f0.step * dt),
        damage=float(ok.sum() / n_full) if n_full else 1.0,
        sizes=sizes,
        areas=areas,
        keels=keels,
        level_draft=level,
        strain=strain,
        dstrain=dstrain,
        k=k,
        P=P,
        grid=grid,
        damage_map=dmap,
        info={
            "d0_m": d0,
            "thickness_m": float(thickness),
            "dt_s": float(dt),
            "cell_m": cell,
            "keel_cell_m": keel_cell,
            "dump_end": str(files[i1]),
            "dump_start": str(files[i0]),
        },
    )


def _time_step(rd: Path, breaks: np.ndarray) -> float:
    """dt (s): run.json's, else the break log's time over step."""
    run = RunFolder(rd).read_run()
    dt = run.get("dt_s") if run is not None else None
    if dt is None and len(breaks) and breaks["step"][-1] > 0:
        dt = float(breaks["time"][-1] / breaks["step"][-1])
    if dt is None:
        raise ValueError("run_dir: cannot tell the time step (no run.json dt_s, no breaks)")
    return dt


def _thickness(rd: Path, data, d0: float) -> float:
    """The ice thickness (m): scene.json's, else the body's height plus a layer."""
    sj = RunFolder(rd).scene_json
    thickness = json.loads(sj.read_text()).get("thickness") if sj.is_file() else None
    if thickness is None:
        z = data.positions[:, 2]
        thickness = float(z.max() - z.min() + d0 / math.sqrt(2.0))
    return thickness


def _window(steps: np.ndarray, dt: float, step: int | None, window: float) -> tuple[int, int, float]:
    """(start dump, end dump, end time in s) of the strain window: the end at
    ``step`` (default the last dump), the start nearest ``window`` s before."""
    if step is None:
        i1 = len(steps) - 1
    elif np.any(steps == step):
        i1 = int(np.flatnonzero(steps == step)[0])
    else:
        raise ValueError(f"step: no dump at step {step} (dumps at {steps.tolist()})")
    t1 = steps[i1] * dt
    i0 = int(np.argmin(np.abs(steps[: i1 + 1] * dt - (t1 - window))))
    if i0 == i1 and i1 > 0:
        i0 = i1 - 1
    return i0, i1, t1
