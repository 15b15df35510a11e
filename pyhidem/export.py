"""The rheology as continuum sea-ice models take it: ``pyhidem export DIR --to FORMAT``.

From what a run folder measured (``rheology.json``, the thermo log, ``scene.json``)
this fits the parameters of the continuum models that use such a rheology and
writes them under ``DIR/export/``:

* ``params.json`` (``--to json``): every parameter with its unit, uncertainty,
  status, the d range and levels it came from, and the model it belongs to;
* ``nextsim.cfg`` (``--to nextsim``): a ``[dynamics]`` section of a neXtSIM
  ``.cfg`` (its option names ``dynamics.young``, ``dynamics.nu0``, ...), a comment
  per line naming the measurement;
* ``nextsimdg.cfg`` (``--to nextsimdg``): the same with the member names of
  nextsimdg's ``BBMParameters``;
* ``params.md`` (``--to table``): a Markdown table;
* ``fields.nc`` (``--fields netcdf``): damage, shear-strain change and
  broken-beam density of every dumped step on a regular x-y grid, CF-style
  netCDF (xarray).

Only resolved values are fitted; lower bounds stay bounds. A parameter one run
cannot constrain is left out with the reason -- never a default passed off as
measured. Units SI.

Relations used (our d: the fraction of intact beams, 1 intact; neXtSIM's damage
is 1 - d): the probes' G = d(sigma_y - sigma_x)/d(eps_y - eps_x) is E/(1 + nu)
for an isotropic plate, so E0 = G0 (1 + nu) with G0 the intact fit G = G0 d;
with the x edges held the G probe's sigma_x share is nu (with them free, its
lateral strain ratio is); neXtSIM's relaxation time lambda = lambda0 (1 - D)^(alpha - 1)
with E = E0 (1 - D) gives eta = E lambda = E0 lambda0 d^alpha, so alpha is the
exponent of eta ~ d^alpha and lambda0 = eta0 / E0.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Parameter", "fit_parameters", "export", "write_fields", "FORMATS"]

FORMATS = ("json", "nextsim", "nextsimdg", "table")
#: a resolved eta-d exponent needs at least this span of d (max/min) ...
MIN_D_SPAN = 2.0
#: ... and at most this relative uncertainty to go into a model's config
MAX_REL_ERR = 0.5
#: the undamaged moduli come from this many resolved levels of the highest d
INTACT_LEVELS = 3


@dataclass
class Parameter:
    """One fitted parameter (SI units)."""

    name: str
    model: str
    unit: str
    status: str  # resolved | lower_bound | left out
    value: float | None = None
    uncertainty: float | None = None
    measured_from: str = ""
    d_range: tuple | None = None
    levels: list = field(default_factory=list)
    reason: str = ""

    def to_dict(self) -> dict:
        return asdict(self)

    @property
    def usable(self) -> bool:
        return self.status == "resolved" and self.value is not None


def _rows(rj: dict, quantity: str, status: str = "resolved") -> list[dict]:
    return [r for r in rj["rows"] if r[quantity]["status"] == status]


def _young_and_poisson(rj: dict, d_min: float, scene) -> tuple[Parameter, Parameter, Parameter]:
    """G0 (intact fit), nu (the G probe's sigma_x share or lateral ratio), E0 = G0 (1 + nu),
    each noted as the lattice orientation's (:meth:`Scene.anisotropy_caveat`)."""
    from .theory import TheoryError, fit_intact

    before = [r for r in _rows(rj, "G") if r["d"] >= d_min]
    # the undamaged moduli: the levels nearest the intact state (G does not follow G0 d as d falls)
    rows = sorted(before, key=lambda r: -r["d"])[:INTACT_LEVELS]
    levels = [r["level"] for r in rows]
    d_range = (min(r["d"] for r in rows), max(r["d"] for r in rows)) if rows else None
    try:
        fit = fit_intact([r["d"] for r in rows], [r["G"]["value"] for r in rows], d_min=d_min)
        G0 = Parameter(
            "G0",
            "intact ice",
            "Pa",
            "resolved",
            fit.S0.value,
            fit.S0.stderr,
            f"fit G = G0 d over the {INTACT_LEVELS} resolved G of the highest d (theory.fit_intact)",
            d_range,
            levels,
        )
    except (TheoryError, ValueError) as exc:
        G0 = Parameter("G0", "intact ice", "Pa", "left out", reason=f"intact fit of G: {exc}")
    ratios = [r["G"].get("sigma_x_ratio") or r["G"].get("lateral_ratio") for r in rows]
    ratios = [x for x in ratios if x is not None and x > 0]
    if len(ratios) >= 2:
        a = np.array(ratios)
        nu = Parameter(
            "nu0",
            "intact ice",
            "1",
            "resolved",
            float(a.mean()),
            float(a.std(ddof=1) / math.sqrt(a.size)),
            "the G probe's sigma_x share (x held) or lateral strain ratio (x free)",
            d_range,
            levels,
        )
    else:
        nu = Parameter(
            "nu0",
            "intact ice",
            "1",
            "left out",
            reason=f"{len(ratios)} resolved G probe(s) with a Poisson ratio (need 2)",
        )
    if G0.usable and nu.usable:
        E = G0.value * (1 + nu.value)
        err = math.hypot(G0.uncertainty * (1 + nu.value), G0.value * nu.uncertainty)
        E0 = Parameter("E0", "neXtSIM BBM / MEB", "Pa", "resolved", E, err, "E0 = G0 (1 + nu0)", d_range, levels)
    else:
        E0 = Parameter("E0", "neXtSIM BBM / MEB", "Pa", "left out", reason="needs G0 and nu0")
    for p in (G0, nu, E0):
        if p.usable:
            p.measured_from += f"; {scene.anisotropy_caveat()}"
    return G0, nu, E0


def _eta_exponent(rj: dict) -> Parameter:
    """alpha of eta ~ d^alpha from the resolved eta (theory.fit_maxwell)."""
    from .theory import TheoryError, fit_maxwell

    rows = _rows(rj, "eta")
    if len(rows) < 3:
        return Parameter(
            "alpha",
            "neXtSIM BBM / MEB; damage-viscosity",
            "1",
            "left out",
            reason=f"{len(rows)} resolved eta (need 3; lower bounds are censored, not values)",
        )
    d = np.array([r["d"] for r in rows])
    eta = np.array([r["eta"]["value"] for r in rows])
    err = np.array([r["eta"].get("uncertainty") or np.nan for r in rows])
    try:
        fit = fit_maxwell(d, eta, err if np.all(np.isfinite(err) & (err > 0)) else None)
    except (TheoryError, ValueError) as exc:
        return Parameter("alpha", "neXtSIM BBM / MEB; damage-viscosity", "1", "left out", reason=str(exc))
    p = Parameter(
        "alpha",
        "neXtSIM BBM / MEB; damage-viscosity",
        "1",
        "resolved",
        fit.alpha.value,
        fit.alpha.stderr,
        "fit ln eta = ln eta0 + alpha ln d over the resolved eta (theory.fit_maxwell)",
        (float(d.min()), float(d.max())),
        [r["level"] for r in rows],
    )
    span = d.max() / d.min()
    if span < MIN_D_SPAN or not abs(p.uncertainty) <= MAX_REL_ERR * abs(p.value):
        p.status = "left out"
        p.reason = (
            f"fitted {p.value:.3g} +- {p.uncertainty:.2g} over d {d.min():.3g}-{d.max():.3g} (a span of "
            f"{span:.2f}, need {MIN_D_SPAN:g}, and a relative uncertainty <= {MAX_REL_ERR:g}): a local "
            "slope, not the exponent of eta(d)"
        )
    return p


def _relaxation_time(rj: dict, E0: Parameter, d_min: float) -> Parameter:
    """lambda0 = eta0/E0: a lower bound where the intact eta is one."""
    lb = [r for r in _rows(rj, "eta", "lower_bound") if r["d"] >= d_min]
    res = [r for r in _rows(rj, "eta") if r["d"] >= d_min]
    name, model = "lambda0", "neXtSIM BBM / MEB (undamaged_time_relaxation_sigma)"
    if not E0.usable:
        return Parameter(name, model, "s", "left out", reason="needs E0")
    if res:
        return Parameter(
            name, model, "s", "left out", reason="resolved eta of intact ice needs eta0 by a fit; not made here"
        )
    if not lb:
        return Parameter(name, model, "s", "left out", reason="no eta of the intact ice (resolved or a bound)")
    best = max(lb, key=lambda r: r["eta"]["value"] / r["d"])
    eta0 = best["eta"]["value"] / best["d"]  # eta >= eta0 d at the least: the linear intact law
    return Parameter(
        name,
        model,
        "s",
        "lower_bound",
        eta0 / E0.value,
        None,
        f"eta of the intact ice is a lower bound (a solid through the probe's window or its extension); "
        f"eta0 >= {eta0:.3g} Pa s at level {best['level']} (eta/d), over E0",
        (best["d"], best["d"]),
        [best["level"]],
        "a bound set by the probe's window, not a value: left out of the model configs",
    )


def _strength(folder: Path, scene) -> Parameter:
    """The peak compressive stress sigma_y of the run at its confinement."""
    from .dumps import merge_thermo, read_thermo
    from .folder import RunFolder
    from .rheology import loading_peak

    cols = ["v_sigy", "v_sigx", "v_damage"]
    t = merge_thermo(read_thermo(RunFolder(folder).log), cols)
    k, censored = loading_peak(t["v_sigy"])
    peak = float(t["v_sigy"][k])
    at = f"at sigma_x = {t['v_sigx'][k]:.3g} Pa and d = {t['v_damage'][k]:.3f}"
    if censored:
        status, source = (
            "lower_bound",
            f"sigma_y at the end of the loading (thermo), {at}: still rising, the ice had not failed",
        )
        reason = f"no peak: sigma_y was still rising at {peak:.3g} Pa when the loading stopped"
    else:
        status, source = "left out", f"peak sigma_y of the run (thermo), {at}"
        reason = f"the run peaked at {peak:.3g} Pa, {scene.peak_caveat()}"
    return Parameter(
        "compr_strength", "neXtSIM BBM / MEB (compr_strength)", "Pa", status, peak, None, source, reason=reason
    )


def _flow_stress(rj: dict, scene) -> Parameter:
    """The rubble's flow stress sigma_y (CICE's P* for compact ice: P = P* h)."""
    rows = _rows(rj, "eta")
    name, model = "P_star", "CICE / SIS2 ice strength (P = P* h exp(-C (1 - A)), A = 1)"
    if len(rows) < 2:
        return Parameter(
            name,
            model,
            "Pa",
            "left out",
            reason=f"{len(rows)} level(s) with resolved flow (need 2): no flow stress measured",
        )
    # sigma_y = (sigma_y - sigma_x) + sigma_x, the probe's own sigma_x (a held edge's reaction
    # is not the run's pressure); logs analysed before it was recorded: the run's pressure
    sx = np.array([r["eta"].get("sigma_x_Pa", scene.pressure) for r in rows])
    s = np.array([r["eta"]["stress_Pa"] for r in rows]) + sx
    return Parameter(
        name,
        model,
        "Pa",
        "resolved",
        float(s.mean()),
        float(s.std(ddof=1) / math.sqrt(s.size)),
        f"sigma_y of the flowing rubble (sigma_y - sigma_x of the eta probes + their sigma_x, "
        f"{sx.mean():.3g} Pa on average); valid at this confinement and rate only",
        (min(r["d"] for r in rows), max(r["d"] for r in rows)),
        [r["level"] for r in rows],
    )


def _left_out_friction() -> list[Parameter]:
    why = (
        "one run gives one confining pressure: the Mohr-Coulomb envelope (cohesion and friction) needs the "
        "strength at two confinements or more"
    )
    return [
        Parameter("tan_phi", "neXtSIM BBM / MEB (tan_phi)", "1", "left out", reason=why),
        Parameter("C_lab", "neXtSIM BBM / MEB (C_lab)", "Pa", "left out", reason=why),
    ]


def fit_parameters(folder) -> list[Parameter]:
    """The parameters the run in ``folder`` constrains, and those it does not (with why)."""
    from .folder import RunFolder
    from .scene import Scene

    rf = RunFolder(folder)
    rj = json.loads((rf.path / "rheology.json").read_text())
    scene = Scene(**json.loads(rf.scene_json.read_text()))
    tr = rj.get("transition") or {}
    d_min = tr["d_before"] if tr.get("found") else 0.0
    G0, nu, E0 = _young_and_poisson(rj, d_min, scene)
    return [
        G0,
        nu,
        E0,
        _eta_exponent(rj),
        _relaxation_time(rj, E0, d_min),
        _strength(rf.path, scene),
        _flow_stress(rj, scene),
        *_left_out_friction(),
    ]


# ---------------------------------------------------------------------------- writers
_NEXTSIM = {
    "E0": "young",
    "nu0": "nu0",
    "alpha": "exponent_relaxation_sigma",
    "lambda0": "undamaged_time_relaxation_sigma",
    "compr_strength": "compr_strength",
    "tan_phi": "tan_phi",
    "C_lab": "C_lab",
}
_NEXTSIMDG = {
    "E0": "young",
    "nu0": "nu0",
    "alpha": "alpha",
    "lambda0": "lambda0",
    "compr_strength": "comprCap",
    "tan_phi": "mu",
    "C_lab": "cLab",
}


def _cfg(params: list[Parameter], names: dict, head: list[str]) -> str:
    lines = list(head)
    for p in params:
        key = names.get(p.name)
        if key is None:
            continue
        if p.usable:
            err = f" +- {p.uncertainty:.2g}" if p.uncertainty is not None else ""
            lines.append(f"{key}={p.value:.6g}")
            lines.append(f"#   {p.unit}{err}; from {p.measured_from}")
        else:
            val = f" (>= {p.value:.3g} {p.unit})" if p.status == "lower_bound" else ""
            lines.append(f"# {key}: left out{val}: {p.reason}")
    return "\n".join(lines) + "\n"


def _table(params: list[Parameter], folder: Path) -> str:
    lines = [
        f"Parameters fitted to `{folder.name}` by `pyhidem export` (SI units).",
        "",
        "| parameter | model | value | uncertainty | unit | status | from |",
        "|---|---|---|---|---|---|---|",
    ]
    for p in params:
        v = "-" if p.value is None else (">= " if p.status == "lower_bound" else "") + f"{p.value:.4g}"
        u = "-" if p.uncertainty is None else f"{p.uncertainty:.2g}"
        src = p.measured_from if p.usable or p.status == "lower_bound" else p.reason
        lines.append(f"| {p.name} | {p.model} | {v} | {u} | {p.unit} | {p.status} | {src} |")
    return "\n".join(lines) + "\n"


def export(folder, to: str) -> Path:
    """Write ``DIR/export/`` in format ``to`` (:data:`FORMATS`); return the file."""
    if to not in FORMATS:
        raise ValueError(f"to must be one of {list(FORMATS)}, got {to!r}")
    folder = Path(folder)
    params = fit_parameters(folder)
    out = folder / "export"
    out.mkdir(exist_ok=True)
    src = f"# written by pyhidem export from {folder.name} (rheology.json, the thermo log, scene.json); SI units"
    if to == "json":
        path = out / "params.json"
        path.write_text(json.dumps({"source": str(folder), "parameters": [p.to_dict() for p in params]}, indent=1))
    elif to == "nextsim":
        path = out / "nextsim.cfg"
        path.write_text(_cfg(params, _NEXTSIM, [src, "# the [dynamics] options of neXtSIM", "[dynamics]"]))
    elif to == "nextsimdg":
        path = out / "nextsimdg.cfg"
        head = [
            src,
            "# keys: the members of nextsimdg's BBMParameters (dynamics/src/include/BBMParameters.hpp);",
            "# map them to the configuration keys of your nextsimdg version",
            "[BBMParameters]",
        ]
        path.write_text(_cfg(params, _NEXTSIMDG, head))
    else:
        path = out / "params.md"
        path.write_text(_table(params, folder))
    return path


# ---------------------------------------------------------------------------- fields
def write_fields(folder, cell: float | None = None) -> Path:
    """``DIR/export/fields.nc``: for every dumped step, on one regular x-y grid
    (cell ``cell`` m, default 2 d0): the fraction of intact beams per cell, the
    strain since the first dump (exx, eyy, exy) and the density of broken beams
    (1/m^2); CF-1.8 conventions, netCDF3 (xarray with scipy)."""
    import xarray as xr

    from .datafile import read_data
    from .dumps import dump_files, dump_step, intact_mask, read_break_log, read_dump
    from .folder import RunFolder
    from .fragments import Grid2D, cell_strain, common_positions, damage_map, density_map

    rf = RunFolder(folder)
    files = dump_files(rf.path)
    if not files:
        raise FileNotFoundError(f"{rf.path}: no dumps (the scene's dump_every) to write fields from")
    data = read_data(rf.data_file)
    breaks = read_break_log(rf.breaks)
    d0 = float(data.meta.get("d0", float(np.median(data.diameter))))
    dt = rf.require_run()["dt_s"]
    frames = [read_dump(f) for f in files]
    grid = Grid2D.covering(np.vstack([f.positions[:, :2] for f in frames]), 2.0 * d0 if cell is None else cell)
    maps = {k: [] for k in ("damage", "exx", "eyy", "exy", "broken_density")}
    first = frames[0]
    for fr in frames:
        ok = intact_mask(data.bonds, breaks, step=int(fr.step))
        maps["damage"].append(damage_map(fr.positions, fr.ids, data.bonds, ok, grid))
        _, p0, p1 = common_positions(first.ids, first.positions, fr.ids, fr.positions)
        st = cell_strain(p0, p1, grid)
        for k in ("exx", "eyy", "exy"):
            maps[k].append(getattr(st, k))
        sel = breaks["step"] <= fr.step
        maps["broken_density"].append(density_map(breaks["x"][sel], breaks["y"][sel], grid))
    time = np.array([dump_step(f) for f in files], dtype=float) * dt
    attrs = {
        "damage": ("1", "fraction of intact beams per cell (1 intact, 0 all broken)"),
        "exx": ("1", "strain xx since the first dump"),
        "eyy": ("1", "strain yy since the first dump"),
        "exy": ("1", "shear strain xy since the first dump"),
        "broken_density": ("m-2", "broken beams per unit area, up to the step"),
    }
    ds = xr.Dataset(
        {
            k: (("time", "y", "x"), np.array(v, dtype=np.float64), {"units": attrs[k][0], "long_name": attrs[k][1]})
            for k, v in maps.items()
        },
        coords={
            "time": ("time", time, {"units": "s", "standard_name": "time", "long_name": "time since the run began"}),
            "y": ("y", grid.y_centres, {"units": "m", "long_name": "cell centre y", "axis": "Y"}),
            "x": ("x", grid.x_centres, {"units": "m", "long_name": "cell centre x", "axis": "X"}),
        },
        attrs={
            "Conventions": "CF-1.8",
            "title": f"pyhidem fields of {rf.path.name}",
            "source": "pyhidem export --fields netcdf (dumps, data file, break log)",
        },
    )
    out = rf.path / "export"
    out.mkdir(exist_ok=True)
    path = out / "fields.nc"
    ds.to_netcdf(path, engine="scipy")
    return path
