"""Ice rubble: the beam-free scene, for LAMMPS and for LIGGGHTS (SI units).

After fragmentation the ice is granular: fragments pressed against each other
with Hertz--Mindlin contacts and friction. That phase needs no beams, so it runs
in LIGGGHTS as well as in LAMMPS. A :class:`Rubble` describes the scene once and
:func:`write_rubble` writes it for either engine from the templates
``decks/rubble.lammps`` and ``decks/rubble.liggghts``:

* fragments: one sphere per fragment, diameters drawn from a truncated power law
  n(d) ~ d^-size_exponent between ``d_min`` and ``d_max`` (SPEC.md's fragment
  sizes, n(s) ~ s^-2.2), packed without overlap to the packing fraction
  ``packing`` by :func:`pack` (random positions, then overlaps removed);
* the protocol of the beam scene, in the granular form: y is compressed between
  two flat walls, the one at y = 0 still, the one at y = ``ly`` moving in at
  ``strain_rate * ly``; x is confined by ``confining_pressure`` on fragments
  that leave the footprint 0 < x < ``lx`` (a force P d_i^2, as the beam scene
  pushes each particle with P d0^2); z is closed by two flat static walls;
  gravity is optional (``g``, off by default);
* contacts: Hertz normal force with damping from the coefficient of
  restitution, Mindlin tangential stiffness with history and Coulomb friction --
  LIGGGHTS's ``pair_style gran model hertz tangential history`` and, set to the
  same formulas, LAMMPS's ``pair_style granular hertz/material ... tangential
  mindlin NULL x_t mu damping coeff_restitution`` (see :func:`tangential_damping_ratio`).

Walls: LAMMPS moves a flat wall as a ``fix wall/gran/region`` on a moving plane
region and reports the wall force through the fix's ``contacts`` array;
LIGGGHTS moves a flat STL mesh (``fix mesh/surface/stress`` + ``fix move/mesh``)
whose ``mesh/surface/stress`` reports the force. Both are exact planes for a
sphere (LIGGGHTS's primitive walls cannot move, only shear; LAMMPS has no mesh walls).

Measures (:func:`analyze_rubble`): the effective stress
sigma = (sigma_top + sigma_bottom)/2 - sigma_x (Pa; wall forces over the nominal
wall area ``lx * lz``, minus the confinement forces over ``ly * lz``) averaged
over the strain window ``window``, at the rate ``strain_rate`` and at
``rate_ratio`` times it; eta = delta(sigma)/delta(strain rate) between them (Pa s):
the rate-independent (frictional, elastic) part of the stress cancels.

Example
-------
>>> from pyhidem.rubble import rubble_preset, write_rubble
>>> r = rubble_preset("tiny", strain_rate=0.4)          # doctest: +SKIP
>>> write_rubble(r, "rub-lg", engine="liggghts")       # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .scene import ParameterError, Settable

__all__ = [
    "Rubble",
    "RubbleDeck",
    "RubbleResult",
    "ENGINES",
    "RUBBLE_PRESETS",
    "RUBBLE_SIZES",
    "rubble_preset",
    "fragment_diameters",
    "pack",
    "rayleigh_time",
    "choose_rubble_timestep",
    "tangential_damping_ratio",
    "write_rubble",
    "run_rubble",
    "read_rubble_log",
    "analyze_rubble",
    "window_stress",
    "rubble_width_strain",
    "liggghts_executable",
    "LiggghtsError",
]

#: engines a rubble deck can be written for
ENGINES = ("lammps", "liggghts")
RUBBLE_SIZES = ("tiny", "demo")
#: the two loading rates of a folder: deck tag -> factor on ``strain_rate``
_RUNS = ("fast", "slow")


@dataclass
class Rubble(Settable):
    """Every parameter of a rubble compression (SI units).

    Geometry
        ``lx`` (m): footprint width in x (confined outside it); ``ly`` (m):
        distance between the y walls at the start (the loading axis); ``lz``
        (m): distance between the z walls; ``d_min``, ``d_max`` (m): smallest
        and largest fragment diameter; ``size_exponent``: n(d) ~ d^-size_exponent;
        ``packing``: packing fraction of the start (fragment volume over
        ``lx * ly * lz``); ``seed``.
    Ice
        ``rho_i`` (kg/m^3), ``E`` (Pa) and ``nu``: the fragments' material
        (contact stiffness of the Hertz and Mindlin laws); ``restitution``:
        normal coefficient of restitution; ``friction``: Coulomb coefficient;
        ``g`` (m/s^2, along -z; 0 = off).
    Loading
        ``strain_rate`` (1/s): the moving wall's speed over ``ly``; ``rate_ratio``:
        the second run (for eta) goes at ``rate_ratio * strain_rate``;
        ``strain_max``: both runs stop there; ``window``: (lo, hi) strain range
        over which the stresses are averaged; ``confining_pressure`` (Pa) in x.
    Time and output
        ``dt`` (s, None = ``safety`` x the Rayleigh time of the smallest
        fragment); ``thermo_every``, ``dump_every`` (steps; None = about 400
        thermo rows, no dumps).
    """

    _kind = "rubble"  # names it in parameter errors (not a field)

    size: str = "tiny"
    lx: float = 8.0
    ly: float = 8.0
    lz: float = 4.0
    d_min: float = 0.5
    d_max: float = 1.0
    size_exponent: float = 2.2
    packing: float = 0.55
    seed: int = 1
    rho_i: float = 917.0
    E: float = 1.0e9
    nu: float = 0.3
    restitution: float = 0.5
    friction: float = 0.4
    g: float = 0.0
    strain_rate: float = 0.5
    rate_ratio: float = 0.5
    strain_max: float = 0.15
    window: tuple = (0.05, 0.15)
    confining_pressure: float = 1.0e4
    dt: float | None = None
    safety: float = 0.15
    thermo_every: int | None = None
    dump_every: int | None = None

    def __post_init__(self):
        self.window = tuple(float(w) for w in self.window)
        self.validate()

    # -- validation ---------------------------------------------------------------
    def validate(self) -> None:
        """Raise :class:`~pyhidem.scene.ParameterError` naming the first bad parameter."""

        def positive(name):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(f"{name} must be a finite number > 0, got {v!r}")

        for name in (
            "lx",
            "ly",
            "lz",
            "d_min",
            "d_max",
            "packing",
            "rho_i",
            "E",
            "restitution",
            "strain_rate",
            "rate_ratio",
            "strain_max",
            "safety",
        ):
            positive(name)
        if self.size not in RUBBLE_SIZES:
            raise ParameterError(f"size must be one of {list(RUBBLE_SIZES)}, got {self.size!r}")
        if self.d_max < self.d_min:
            raise ParameterError(f"d_max = {self.d_max} m must be >= d_min = {self.d_min} m")
        for name in ("lx", "ly", "lz"):
            if getattr(self, name) < 2 * self.d_max:
                raise ParameterError(f"{name} = {getattr(self, name)} m must be >= 2 d_max = {2 * self.d_max} m")
        if not self.packing < 0.6:
            raise ParameterError(
                f"packing must be < 0.6 (random spheres between walls are packed "
                f"without overlap only below jamming), got {self.packing}"
            )
        if not -1.0 < self.nu < 0.5:
            raise ParameterError(f"nu must be in (-1, 0.5), got {self.nu}")
        if not self.restitution <= 1.0:
            raise ParameterError(f"restitution must be in (0, 1], got {self.restitution}")
        for name in ("friction", "g", "confining_pressure", "size_exponent"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ParameterError(f"{name} must be a finite number >= 0, got {v!r}")
        if self.rate_ratio == 1.0:
            raise ParameterError("rate_ratio must differ from 1 (eta needs two rates)")
        if not self.strain_max < 0.5:
            raise ParameterError(f"strain_max must be < 0.5, got {self.strain_max}")
        if len(self.window) != 2 or not 0.0 <= self.window[0] < self.window[1] <= self.strain_max:
            raise ParameterError(
                f"window must be (lo, hi) strains with 0 <= lo < hi <= strain_max = "
                f"{self.strain_max}, got {self.window}"
            )
        if self.safety > 1.0:
            raise ParameterError(f"safety must be in (0, 1], got {self.safety}")
        if self.dt is not None and not (math.isfinite(self.dt) and self.dt > 0):
            raise ParameterError(f"dt must be > 0 (s) or None, got {self.dt!r}")
        for name in ("thermo_every", "dump_every"):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, int) or v < 1):
                raise ParameterError(f"{name} must be an integer >= 1 or None, got {v!r}")

    # -- derived ----------------------------------------------------------------------
    @property
    def v_wall(self) -> float:
        """Speed of the moving wall, m/s."""
        return self.strain_rate * self.ly

    def rates(self) -> dict:
        """The two strain rates (1/s) of a folder's runs, by deck tag."""
        return {"fast": self.strain_rate, "slow": self.strain_rate * self.rate_ratio}


#: per size: what differs from the :class:`Rubble` defaults
RUBBLE_PRESETS: dict[str, dict] = {
    # the cross-check of the two engines: about 740 fragments, a few seconds per run
    "tiny": dict(),
    # about 5900 fragments, a slower pair of rates (0.2 and 0.1 1/s), to a strain of 0.25;
    # sigma agrees between the engines, eta is not resolved by one pair of runs at
    # these rates (docs/engines.md)
    "demo": dict(lx=16.0, ly=16.0, lz=8.0, strain_rate=0.2, strain_max=0.25, window=(0.1, 0.25)),
}


def rubble_preset(size: str = "tiny", **overrides) -> Rubble:
    """The rubble scene of ``size`` (``tiny`` or ``demo``) with ``overrides``."""
    if size not in RUBBLE_PRESETS:
        raise ParameterError(f"size must be one of {list(RUBBLE_SIZES)} for the rubble scene, got {size!r}")
    values = dict(RUBBLE_PRESETS[size])
    values.update(overrides)
    return Rubble(size=size, **values)


# ------------------------------------------------------------------------ fragments
def fragment_diameters(rng, volume: float, d_min: float, d_max: float, exponent: float) -> np.ndarray:
    """Fragment diameters drawn from a truncated power law.

    Parameters
    ----------
    rng : numpy.random.Generator
    volume : float
        Total sphere volume to reach, m^3; the last diameter drawn crosses it.
    d_min, d_max : float
        Smallest and largest diameter, m.
    exponent : float
        n(d) ~ d^-exponent on [d_min, d_max] (inverse-CDF sampling).

    Returns
    -------
    ndarray
        Diameters, m, in the order drawn.
    """
    if not volume > 0:
        raise ValueError(f"volume must be > 0 (m^3), got {volume!r}")
    out, total = [], 0.0
    while total < volume:
        u = rng.random(256)
        if d_max == d_min:
            d = np.full(256, d_min)
        elif abs(exponent - 1.0) < 1e-12:
            d = d_min * (d_max / d_min) ** u
        else:
            a = 1.0 - exponent
            d = (d_min**a + u * (d_max**a - d_min**a)) ** (1.0 / a)
        cum = total + np.cumsum(math.pi / 6 * d**3)
        k = int(np.searchsorted(cum, volume)) + 1
        out.append(d[:k])
        total = float(cum[min(k, len(cum)) - 1])
    return np.concatenate(out)


def pack(rubble: Rubble, max_iter: int = 5000) -> tuple[np.ndarray, np.ndarray]:
    """Pack the fragments of ``rubble`` without overlap.

    Random centres in the box 0 < x < lx, 0 < y < ly, 0 < z < lz (each sphere
    inside it), then overlaps removed: each overlapping pair is pushed apart by
    its overlap (half each way, weighted by the other's volume), repeatedly,
    until no overlap exceeds 1e-6 d_min (a heavy-ball relaxation).

    Parameters
    ----------
    rubble : Rubble
        Box, sizes, ``packing`` and ``seed`` (the same seed gives the same packing).
    max_iter : int
        Relaxation sweeps allowed.

    Returns
    -------
    positions : (N, 3) ndarray
        Fragment centres, m.
    diameters : (N,) ndarray
        m, largest first.

    Raises
    ------
    ValueError
        Naming ``packing`` when the overlaps are not gone after ``max_iter`` sweeps.
    """
    from scipy.spatial import cKDTree

    r = rubble
    rng = np.random.default_rng(r.seed)
    L = np.array([r.lx, r.ly, r.lz])
    d = fragment_diameters(rng, r.packing * float(np.prod(L)), r.d_min, r.d_max, r.size_exponent)
    d = np.sort(d)[::-1]
    rad = 0.5 * d
    lo, hi = rad[:, None], L[None, :] - rad[:, None]
    pos = lo + rng.random((len(d), 3)) * (hi - lo)
    vol = rad**3
    tol = 1e-6 * r.d_min
    vel = np.zeros_like(pos)
    for _ in range(max_iter):
        pairs = cKDTree(pos).query_pairs(2 * rad.max(), output_type="ndarray")
        if not len(pairs):
            break
        i, j = pairs[:, 0], pairs[:, 1]
        dx = pos[j] - pos[i]
        dist = np.linalg.norm(dx, axis=1)
        ov = rad[i] + rad[j] - dist
        m = ov > tol
        if not m.any():
            break
        i, j, dx, dist, ov = i[m], j[m], dx[m], dist[m], ov[m]
        n = dx / np.maximum(dist, 1e-12)[:, None]
        wi = vol[j] / (vol[i] + vol[j])
        push = np.zeros_like(pos)
        np.add.at(push, i, -(ov * wi)[:, None] * n)
        np.add.at(push, j, (ov * (1 - wi))[:, None] * n)
        # heavy-ball relaxation: pushes with memory (momentum 0.9) get through
        # the many-contact stage far faster than plain sweeps
        vel = 0.9 * vel + 0.5 * push
        new = np.clip(pos + vel, lo, hi)
        vel, pos = new - pos, new
    else:
        raise ValueError(
            f"packing = {r.packing}: the fragments could not be packed without "
            f"overlap in {max_iter} sweeps; use a smaller packing"
        )
    return pos, d


# ------------------------------------------------------------------------ contacts
def rayleigh_time(rubble: Rubble) -> float:
    """Rayleigh-wave time (s) of the smallest fragment: pi r sqrt(rho/G) / (0.1631 nu + 0.8766)."""
    G = rubble.E / (2 * (1 + rubble.nu))
    return math.pi * 0.5 * rubble.d_min * math.sqrt(rubble.rho_i / G) / (0.1631 * rubble.nu + 0.8766)


def choose_rubble_timestep(rubble: Rubble) -> tuple[float, str]:
    """(dt in s, why): the given ``dt`` or ``safety`` x :func:`rayleigh_time`
    (the DEM convention for contacts; :func:`pyhidem.timestep.pick_timestep`)."""
    from .timestep import pick_timestep

    bound = {
        f"smallest fragment (d = {rubble.d_min:g} m, E = {rubble.E:g} Pa, nu = {rubble.nu:g})": rayleigh_time(rubble)
    }
    return pick_timestep(bound, rubble.safety, rubble.dt, what="Rayleigh time")


def tangential_damping_ratio(nu: float) -> float:
    """x_gamma_t of LAMMPS's ``tangential mindlin NULL x_gamma_t mu`` that makes
    its tangential damping LIGGGHTS's: gamma_t/gamma_n = sqrt(S_t/S_n) with
    S_t = 8 G* sqrt(R* delta), S_n = 2 E* sqrt(R* delta) for one material,
    i.e. sqrt(4 G*/E*) = sqrt(2 (1 - nu)/(2 - nu))."""
    if not -1.0 < nu < 0.5:
        raise ValueError(f"nu must be in (-1, 0.5), got {nu!r}")
    return math.sqrt(2.0 * (1.0 - nu) / (2.0 - nu))


# ------------------------------------------------------------------------ decks
@dataclass
class RubbleDeck:
    """What :func:`write_rubble` wrote (SI units)."""

    folder: Path
    engine: str
    decks: dict  # tag ("fast", "slow") -> deck path
    data_file: Path
    n_fragments: int
    dt: float
    dt_reason: str
    steps: dict  # tag -> steps
    rates: dict  # tag -> strain rate, 1/s


def _write_data(path: Path, pos: np.ndarray, d: np.ndarray, box: np.ndarray, rho: float) -> None:
    """A data file for ``atom_style sphere`` (LAMMPS) / ``granular`` (LIGGGHTS):
    ``id type diameter density x y z``."""
    with open(path, "w") as fh:
        fh.write(f"pyhidem rubble: {len(d)} fragments (SI units)\n\n{len(d)} atoms\n1 atom types\n\n")
        for k, ax in enumerate("xyz"):
            fh.write(f"{box[k, 0]:.10g} {box[k, 1]:.10g} {ax}lo {ax}hi\n")
        fh.write("\nAtoms\n\n")
        for n in range(len(d)):
            fh.write(f"{n + 1} 1 {d[n]:.10g} {rho:.10g} {pos[n, 0]:.12g} {pos[n, 1]:.12g} {pos[n, 2]:.12g}\n")


def _write_stl(path: Path, y: float, x0: float, x1: float, z0: float, z1: float, normal_y: float) -> None:
    """A flat rectangle at height y as two ASCII-STL triangles."""
    corners = [(x0, y, z0), (x1, y, z0), (x1, y, z1), (x0, y, z1)]
    tris = [(0, 1, 2), (0, 2, 3)] if normal_y > 0 else [(0, 2, 1), (0, 3, 2)]
    lines = ["solid wall"]
    for t in tris:
        lines += [f"  facet normal 0 {normal_y:g} 0", "    outer loop"]
        lines += [f"      vertex {corners[k][0]:.10g} {corners[k][1]:.10g} {corners[k][2]:.10g}" for k in t]
        lines += ["    endloop", "  endfacet"]
    lines.append("endsolid wall")
    path.write_text("\n".join(lines) + "\n")


def write_rubble(rubble: Rubble, out, engine: str = "lammps") -> RubbleDeck:
    """Write the rubble scene into a folder for one engine.

    Parameters
    ----------
    rubble : Rubble
        The scene (the same one gives the same fragments on either engine).
    out : str or Path
        Folder to write (created).
    engine : {"lammps", "liggghts"}

    Returns
    -------
    RubbleDeck
        Paths, fragment count, time step (s), steps and rates (1/s).

    Notes
    -----
    Files: ``rubble.data`` (the fragments), the deck at ``strain_rate``
    (``in.lammps`` or ``in.liggghts``) and the one at ``rate_ratio`` times it
    (``in.slow.lammps`` / ``in.slow.liggghts``), for LIGGGHTS the wall meshes
    ``wall_top.stl`` and ``wall_bottom.stl``, and ``rubble.json`` (every
    parameter, the rates and the steps). Run them with ``lmp -in in.lammps``
    / ``liggghts -in in.liggghts`` or :func:`run_rubble`.
    """
    from .deck import DECKS_DIR, render_file

    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {list(ENGINES)}, got {engine!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = rubble
    pos, d = pack(r)
    pad = 0.5 * r.lx
    box = np.array([[-pad, r.lx + pad], [-r.d_max, r.ly + r.d_max], [-r.d_max, r.lz + r.d_max]])
    _write_data(out / "rubble.data", pos, d, box, r.rho_i)
    dt, reason = choose_rubble_timestep(r)
    ext = "lammps" if engine == "lammps" else "liggghts"
    template = DECKS_DIR / f"rubble.{ext}"
    if not template.exists():
        raise FileNotFoundError(f"no deck template {template.name} in {DECKS_DIR}")
    common = _rubble_values(r, len(d), box, dt, reason, engine, out)
    gravity = f"fix             gravity all gravity {r.g!r} vector 0 0 -1" if r.g > 0 else "# (no gravity)"
    decks, steps = {}, {}
    for tag, rate in r.rates().items():
        name = f"in.{ext}" if tag == "fast" else f"in.{tag}.{ext}"
        n_steps = int(math.ceil(r.strain_max / rate / dt))
        thermo = r.thermo_every or max(1, n_steps // 400)
        dumps = _rubble_dumps(r, tag, engine, out)
        text = render_file(
            template,
            template.name,
            dict(
                common,
                deck_name=name,
                strain_rate=rate,
                v_wall=rate * r.ly,
                steps=n_steps,
                thermo=thermo,
                dumps=dumps,
                gravity=gravity,
            ),
        )
        (out / name).write_text(text)
        decks[tag], steps[tag] = out / name, n_steps
    meta = {
        "engine": engine,
        "rubble": r.to_dict(),
        "n_fragments": int(len(d)),
        "dt_s": dt,
        "dt_reason": reason,
        "rates_1_per_s": r.rates(),
        "steps": steps,
        "decks": {k: v.name for k, v in decks.items()},
        "logs": {k: _log_name(engine, k) for k in decks},
        "packing_fraction": float(np.sum(math.pi / 6 * d**3) / (r.lx * r.ly * r.lz)),
        "units": {"sigma": "Pa", "eta": "Pa s", "rates": "1/s", "lengths": "m"},
    }
    (out / "rubble.json").write_text(json.dumps(meta, indent=1) + "\n")
    return RubbleDeck(
        folder=out,
        engine=engine,
        decks=decks,
        data_file=out / "rubble.data",
        n_fragments=int(len(d)),
        dt=dt,
        dt_reason=reason,
        steps=steps,
        rates=r.rates(),
    )


def _rubble_values(r: Rubble, n: int, box: np.ndarray, dt: float, reason: str, engine: str, out: Path) -> dict:
    """The template values both rates share; for LIGGGHTS also the wall meshes (written)."""
    common = dict(
        size=r.size,
        n=n,
        d_min=r.d_min,
        d_max=r.d_max,
        ly=r.ly,
        lx=r.lx,
        lz=r.lz,
        P=r.confining_pressure,
        g=r.g,
        dt=dt,
        dt_reason=reason,
        data_file="rubble.data",
        skin=0.1 * r.d_min,
        E=r.E,
        nu=r.nu,
        restitution=r.restitution,
        friction=r.friction,
        rho_i=r.rho_i,
        area_y=r.lx * r.lz,
        area_x=r.ly * r.lz,
        strain_max=r.strain_max,
    )
    if engine == "lammps":
        common["x_gamma_t"] = tangential_damping_ratio(r.nu)
    else:
        # flat meshes a little inside the box (LIGGGHTS wants its meshes in the domain)
        x0, x1 = box[0, 0] + 0.01 * r.d_min, box[0, 1] - 0.01 * r.d_min
        z0, z1 = box[2, 0] + 0.01 * r.d_min, box[2, 1] - 0.01 * r.d_min
        _write_stl(out / "wall_top.stl", r.ly, x0, x1, z0, z1, -1.0)
        _write_stl(out / "wall_bottom.stl", 0.0, x0, x1, z0, z1, 1.0)
        common.update(stl_top="wall_top.stl", stl_bot="wall_bottom.stl")
    return common


def _rubble_dumps(r: Rubble, tag: str, engine: str, out: Path) -> str:
    """The dump lines of the deck at rate ``tag`` (the engines differ in their format)."""
    if r.dump_every:
        (out / "dumps").mkdir(exist_ok=True)
        dumps = f"dump            frags all custom {r.dump_every} dumps/{tag}.*.txt id type radius x y z vx vy vz\n"
        # LIGGGHTS (an older LAMMPS) takes one format for the whole line and
        # writes 6 digits without it
        dumps += (
            'dump_modify     frags sort id format "%d %d' + " %.10g" * 7 + '"'
            if engine == "liggghts"
            else "dump_modify     frags sort id format float %.10g"
        )
    else:
        dumps = "# (no dumps: dump_every)"
    return dumps


def _log_name(engine: str, tag: str) -> str:
    ext = "lammps" if engine == "lammps" else "liggghts"
    return f"log.{ext}" if tag == "fast" else f"log.{tag}.{ext}"


# ------------------------------------------------------------------------ running
class LiggghtsError(RuntimeError):
    """LIGGGHTS stopped with an ERROR (quoted) or a non-zero exit status."""


def liggghts_executable() -> str:
    """``liggghts`` on PATH (Debian: /usr/bin/liggghts); FileNotFoundError if absent."""
    exe = shutil.which("liggghts") or ("/usr/bin/liggghts" if os.access("/usr/bin/liggghts", os.X_OK) else None)
    if not exe:
        raise FileNotFoundError("no `liggghts` found (Debian: apt-get install liggghts)")
    return exe


def _run_liggghts(folder: Path, deck: str, log: str, timeout: float | None) -> str:
    cmd = [liggghts_executable(), "-in", deck, "-log", log]
    # LIGGGHTS aborts through MPI_Abort on an ERROR, which loses fully buffered
    # output (the ERROR line included): make stdout line-buffered
    if shutil.which("stdbuf"):
        cmd = ["stdbuf", "-oL", "-eL"] + cmd
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_", "PMI_", "HYDRA_", "MPICH_"))}
    env["OMP_NUM_THREADS"] = "1"
    proc = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, errors="replace", env=env, timeout=timeout)
    out = proc.stdout + proc.stderr
    if proc.returncode != 0 or "ERROR" in proc.stdout:
        m = re.search(r"^.*ERROR.*$", out, re.M)
        what = m.group(0).strip() if m else "\n".join(out.splitlines()[-15:])
        raise LiggghtsError(f"liggghts -in {deck} failed in {folder} (exit status {proc.returncode}): {what}")
    return out


def run_rubble(folder, tags=_RUNS, timeout: float | None = 600.0) -> dict:
    """Run the decks of a :func:`write_rubble` folder with its engine, serially.

    Parameters
    ----------
    folder : str or Path
        Written by :func:`write_rubble` (its ``rubble.json`` names the engine).
    tags : sequence of str
        Which decks: ``"fast"`` (``strain_rate``), ``"slow"`` (``rate_ratio`` x it).
    timeout : float or None
        Per deck, s.

    Returns
    -------
    dict
        Tag -> wall time of the run, s.

    Raises
    ------
    pyhidem.launch.LammpsError, LiggghtsError
        The engine stopped with an error (its ERROR line quoted).
    ValueError
        A tag the folder has no deck for.

    Notes
    -----
    LAMMPS is the PyPI wheel's ``lmp`` (:func:`pyhidem.engine.lmp_executable`),
    LIGGGHTS the ``liggghts`` on PATH (:func:`liggghts_executable`).
    """
    from .launch import run_deck

    folder = Path(folder)
    meta = json.loads((folder / "rubble.json").read_text())
    engine, walls = meta["engine"], {}
    for tag in tags:
        if tag not in meta["decks"]:
            raise ValueError(f"tags: {tag!r} is not one of {sorted(meta['decks'])}")
        t0 = time.perf_counter()
        if engine == "lammps":
            run_deck(None, folder, np=1, name=meta["decks"][tag], log=meta["logs"][tag], timeout=timeout)
        else:
            _run_liggghts(folder, meta["decks"][tag], meta["logs"][tag], timeout)
        walls[tag] = time.perf_counter() - t0
    return walls


# ------------------------------------------------------------------------ analysis
_COLUMNS = ("simt", "eps", "sigtop", "sigbot", "sigx")


def read_rubble_log(path) -> dict[str, np.ndarray]:
    """The thermo table of a rubble log, from either engine.

    Parameters
    ----------
    path : str or Path
        ``log.lammps`` / ``log.liggghts`` (or a ``slow`` one).

    Returns
    -------
    dict of str to ndarray
        ``Step``, ``simt`` (s), ``eps`` (1), ``sigtop``, ``sigbot``, ``sigx``
        (Pa), the runs joined (:func:`pyhidem.dumps.merge_thermo`).

    Notes
    -----
    LAMMPS heads a variable's column ``v_name``, LIGGGHTS just ``name``; both
    come back as ``name``.
    """
    from .dumps import merge_thermo, parse_thermo

    blocks = []
    for b in parse_thermo(Path(path).read_text(errors="replace")):
        blocks.append({(k[2:] if k.startswith(("v_", "c_", "f_")) else k): v for k, v in b.items()})
    blocks = [b for b in blocks if all(c in b for c in _COLUMNS)]
    if not blocks:
        raise ValueError(f"{path}: no thermo rows with the rubble columns {list(_COLUMNS)}")
    return merge_thermo(blocks, _COLUMNS)


@dataclass
class RubbleResult:
    """What :func:`analyze_rubble` measured in one folder (SI units)."""

    engine: str
    rates: dict  # tag -> strain rate, 1/s
    sigma: dict  # tag -> mean effective stress over the window, Pa
    sigma_sem: dict  # tag -> its standard error (block averages), Pa
    eta_Pa_s: float
    window: tuple

    @property
    def sigma_Pa(self) -> float:
        """The effective stress at ``strain_rate`` (the "fast" run), Pa."""
        return self.sigma["fast"]

    def to_dict(self) -> dict:
        return {
            **dataclasses.asdict(self),
            "sigma_Pa": self.sigma_Pa,
            "units": {"rates": "1/s", "sigma": "Pa", "sigma_sem": "Pa", "eta_Pa_s": "Pa s", "window": "1 (strain)"},
        }


def window_stress(t: dict, window) -> tuple[float, float]:
    """(mean, standard error) in Pa of the effective stress
    (sigtop + sigbot)/2 - sigx over the rows of thermo table ``t``
    (:func:`read_rubble_log`) whose strain lies in ``window`` = (lo, hi); the
    error from 10 consecutive blocks (it counts the stress's trend as noise)."""
    sel = (t["eps"] >= window[0]) & (t["eps"] <= window[1])
    if sel.sum() < 10:
        raise ValueError(f"fewer than 10 thermo rows in the strain window {window}")
    s = 0.5 * (t["sigtop"][sel] + t["sigbot"][sel]) - t["sigx"][sel]
    blocks = np.array_split(s, 10)
    sem = float(np.std([b.mean() for b in blocks], ddof=1) / math.sqrt(len(blocks)))
    return float(s.mean()), sem


def analyze_rubble(folder, window=None) -> RubbleResult:
    """Effective stress of both runs of a folder and eta between them.

    Parameters
    ----------
    folder : str or Path
        A :func:`write_rubble` folder whose two decks have run.
    window : (float, float), optional
        Strain window of the means (default: the scene's ``window``).

    Returns
    -------
    RubbleResult
        sigma (Pa) per run, its block standard error (Pa) and
        eta = delta(sigma)/delta(strain rate) (Pa s). Also written to
        ``folder/rubble_result.json``.
    """
    folder = Path(folder)
    meta = json.loads((folder / "rubble.json").read_text())
    window = tuple(window or meta["rubble"]["window"])
    sigma, sem = {}, {}
    for tag, log in meta["logs"].items():
        sigma[tag], sem[tag] = window_stress(read_rubble_log(folder / log), window)
    rates = meta["rates_1_per_s"]
    eta = (sigma["fast"] - sigma["slow"]) / (rates["fast"] - rates["slow"])
    res = RubbleResult(engine=meta["engine"], rates=rates, sigma=sigma, sigma_sem=sem, eta_Pa_s=eta, window=window)
    (folder / "rubble_result.json").write_text(json.dumps(res.to_dict(), indent=1) + "\n")
    return res


def rubble_width_strain(frame, lx: float) -> float:
    """Lateral strain (1, negative = wider) of the rubble in a dump frame
    (:class:`pyhidem.dumps.DumpFrame` with ``x`` and ``radius``): its extent in x,
    from the 2nd to the 98th percentile of x - r and x + r, against the footprint ``lx`` (m)."""
    x = frame["x"]
    rad = frame["radius"]
    width = np.percentile(x + rad, 98) - np.percentile(x - rad, 2)
    return float((lx - width) / lx)
