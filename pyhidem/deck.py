"""Filling the input-deck templates of ``decks/``.

Templates are plain LAMMPS inputs with ``@name@`` placeholders (LAMMPS's own
``${name}`` and ``$(expr)`` stay untouched). :func:`render` refuses a template
with a placeholder left unfilled or a value that the template does not use, so a
typo cannot silently produce a wrong deck.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["DECKS_DIR", "DeckInfo", "render", "render_file", "template_names", "write_scene"]


def _decks_dir() -> Path:
    """The folder of the deck templates: the package data ``pyhidem/decks``, which
    the wheel fills from ``decks/`` of the source tree, where they are edited
    (pyproject.toml's ``wheel.packages``). The one fallback: pyhidem imported from a
    source checkout (``PYTHONPATH=<checkout>``) has no such copy and reads the
    checkout's ``decks/``."""
    from importlib.resources import files

    packaged = Path(str(files("pyhidem") / "decks"))
    return packaged if packaged.is_dir() else packaged.parent.parent / "decks"


DECKS_DIR = _decks_dir()
_PLACEHOLDER = re.compile(r"@([A-Za-z_][A-Za-z0-9_]*)@")


def template_names() -> list[str]:
    return sorted(p.stem for p in DECKS_DIR.glob("*.lammps"))


def _fmt(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return repr(value) if abs(value) >= 1e-3 or value == 0.0 else f"{value:.12g}"
    return str(value)


def render(name: str, **values) -> str:
    """The template ``decks/<name>.lammps`` with every ``@key@`` replaced."""
    path = DECKS_DIR / f"{name}.lammps"
    if not path.exists():
        raise FileNotFoundError(f"no deck template {name!r} in {DECKS_DIR} (have: {template_names()})")
    return render_file(path, name, values)


def render_file(path: Path, name: str, values: dict) -> str:
    """The template file ``path`` (named ``name`` in errors) with every
    ``@key@`` replaced: every placeholder needs a value and every value a
    placeholder (a KeyError names them), numbers written by ``_fmt``."""
    text = Path(path).read_text()
    wanted = set(_PLACEHOLDER.findall(text))
    missing = wanted - set(values)
    unused = set(values) - wanted
    if missing:
        raise KeyError(f"deck template {name!r} needs values for {sorted(missing)}")
    if unused:
        raise KeyError(f"deck template {name!r} has no placeholder for {sorted(unused)}")
    return _PLACEHOLDER.sub(lambda m: _fmt(values[m.group(1)]), text)


# --------------------------------------------------------------------------
# the compression protocol


@dataclass
class DeckInfo:
    """What :func:`write_scene` wrote (paths) and decided (counts, steps, dt)."""

    folder: Path
    deck: Path
    resume_deck: Path
    data_file: Path
    n_atoms: int
    n_bonds: int
    n_bonds_left_out: int
    dt: float
    dt_reason: str
    settle_steps: int
    load_steps: int
    total_steps: int

    def core_hours(self, atom_steps_per_core_s: float = 1.0e6) -> float:
        """Rough cost, assuming ``atom_steps_per_core_s`` atom-steps per core-second."""
        return self.n_atoms * self.total_steps / atom_steps_per_core_s / 3600.0


def _beam_coeff(scene, eps_c: float | None = None) -> str:
    eps_c = scene.eps_c if eps_c is None else eps_c
    base = f"{scene.E!r} {scene.nu!r} {scene.w!r} {eps_c!r} {scene.alpha!r}"
    if scene.tension != "signed":  # the plugin's default left out: decks as before
        base += f" tension {scene.tension}"
    if scene.beam_damping == 0:
        return base  # no damping: the keyword (and its cost) left out
    gn, gs, gr, gt = scene.beam_damping_coefficients()
    return base + f" damp {gn:.6g} {gs:.6g} {gr:.6g} {gt:.6g}"


def _coeff_lines(scene) -> str:
    """``bond_coeff`` of every bond type: one, or one per strength class
    (``Scene.strength_weibull``), each with its own eps_c."""
    levels = scene.strength_levels()
    if len(levels) == 1:
        return f"bond_coeff      1 {_beam_coeff(scene)}"
    lines = [
        f"# {len(levels)} strength classes: eps_c Weibull (m = {scene.strength_weibull:g}) "
        f"quantiles, mean {scene.eps_c:g}"
    ]
    lines += [f"bond_coeff      {k + 1} {_beam_coeff(scene, e)}" for k, e in enumerate(levels)]
    return "\n".join(lines)


def _bond_types(scene, n_bonds: int) -> int | np.ndarray:
    """Bond type of each beam of the data file: 1, or a random strength class."""
    n = len(scene.strength_levels())
    if n == 1:
        return 1
    rng = np.random.default_rng([scene.seed, 7])
    return rng.integers(1, n + 1, size=n_bonds).astype(np.int64)


def _contacts_block(scene) -> str:
    """Contacts (``pair_style granular``), or a note that the scene has none."""
    if not scene.contacts:
        return "# --- contacts: off (Scene.contacts = False): no pair style, no neighbour lists for contacts"
    return (
        "# --- contacts: Hertz normal force with damping, Mindlin friction (upstream granular)\n"
        "pair_style      granular\n"
        f"pair_coeff      * * hertz/material {_fmt(scene.contact_modulus)} {_fmt(scene.restitution)} "
        f"{_fmt(scene.contact_nu)} tangential mindlin NULL 1.0 {_fmt(scene.friction)} damping tsuji"
    )


def _floating_block(scene) -> str:
    """Gravity and buoyancy, or a note that the scene has neither."""
    if not scene.floating:
        return "# floating: off (Scene.floating = False): no gravity, no fix buoyancy"
    text = (
        f"fix             grav all gravity {_fmt(scene.g)} vector 0 0 -1\n"
        f"fix             float all buoyancy {_fmt(scene.rho_w)} {_fmt(scene.rho_i)} 0.0 "
        f"{_fmt(scene.g)} linear {_fmt(scene.water_drag)}"
    )
    if scene.energy_tally:
        text += "\nfix_modify      float energy yes"
    return text


#: sigma_x of x-edge columns held by ``fix setforce`` (IDs confl, confr): their reaction, the
#: x force the ice puts on them (the fix's vector, before it is replaced), over the x-loaded area
HELD_SIGMA_X = "variable        sigx equal (f_confr[1]-f_confl[1])/(2*v_area_x)"


def _edge_pressure_fixes(P: float, area_x: float, n_elo: int, n_ehi: int, scale: str | None = None) -> str:
    """The two ``fix addforce`` lines of ``edges`` confinement: P area_x shared
    by the particles of each x-edge column, inward; with ``scale`` (an
    equal-style variable's name) each force is that variable times it."""
    lines = []
    for fix, group, force in (("confl", "exlo", P * area_x / n_elo), ("confr", "exhi", -P * area_x / n_ehi)):
        if scale is None:
            lines.append(f"fix             {fix} {group} addforce {_fmt(force)} 0.0 0.0")
        else:
            lines.append(f"variable        {fix}f equal {_fmt(force)}*v_{scale}")
            lines.append(f"fix             {fix} {group} addforce v_{fix}f 0.0 0.0")
    return "\n".join(lines)


def _confinement_block(
    scene,
    x_lo: float,
    x_hi: float,
    gap: float,
    n_elo: int,
    n_ehi: int,
    area_x: float,
    stops: tuple[float, float, float, float, float] | None = None,
) -> str:
    """The confining pressure in x, as ``scene.confinement`` says (constant
    ``fix addforce``; no per-atom variable to evaluate each step). Left out when
    P = 0.

    ``held``: the x-edge columns' x velocity and force are 0 from the start of
    the loading (``fix setforce``; its vector is the force the ice puts on
    them, so sigma_x is their reaction); no pressure. ``edges``: the force P
    area_x shared by the particles of each x-edge column
    (groups ``exlo``, ``exhi``) from the start of the loading; sigma_x is P from
    t = 0. ``outside``: a force P d0^2 (the pressure times the side area of one
    particle) on every particle past the footprint (``x < x_lo`` or ``x >
    x_hi``, regions, ``gap`` m beyond the outermost particles); sigma_x counts
    them, and is 0 until the ice has spread by ``gap`` on a side.

    ``stops`` (edges only): (innermost x of the low edge column, innermost x
    of the high one, the columns' distance Wx0, outermost x of the low column,
    outermost x of the high one), where the stops of ``scene.confinement_stop``
    and ``scene.confinement_spread_stop`` are placed (:func:`_stops_block`)."""
    if scene.confinement == "held":
        return (
            "# confinement (held): the x-edge columns held at their x from the start of the loading\n"
            "# (plane strain in x: the ice can neither spread nor be squeezed in x);\n"
            "# sigma_x = their reaction (compressive positive) over the x-loaded area\n"
            "velocity        exlo set 0.0 NULL NULL units box\n"
            "velocity        exhi set 0.0 NULL NULL units box\n"
            "fix             confl exlo setforce 0.0 NULL NULL\n"
            "fix             confr exhi setforce 0.0 NULL NULL\n" + HELD_SIGMA_X
        )
    P = scene.pressure
    if P == 0:
        return "# confinement: off (confining pressure 0)\nvariable        sigx equal 0.0"
    if scene.confinement == "edges":
        text = (
            f"# confinement (edges): {_fmt(P)} Pa on the x-edge columns from the start of the loading\n"
            f"# (a biaxial test: sigma_x is the pressure from t = 0); {n_elo} + {n_ehi} particles\n"
            + _edge_pressure_fixes(P, area_x, n_elo, n_ehi)
            + "\n"
        )
        if stops is None or (scene.confinement_stop is None and scene.confinement_spread_stop is None):
            return text + f"variable        sigx equal {_fmt(P)}"
        return text + _stops_block(scene, P, stops, area_x, n_elo, n_ehi)
    f = P * scene.d0**2
    spread = 2.0 * gap / (x_hi - x_lo - 2.0 * gap)
    return (
        f"# confinement (outside, the study's rule): {_fmt(P)} Pa on ice past the footprint: a\n"
        f"# particle is pushed once it has moved {gap:.4g} m out, an x strain of {spread:.3g} if the\n"
        f"# ice spreads uniformly (at 10 km the same distance is a strain of {2 * gap / 1e4:.2g}); before\n"
        "# that sigma_x = 0 and the ice is loaded unconfined\n"
        f"region          rconfl block INF {_fmt(x_lo)} INF INF INF INF units box\n"
        f"region          rconfr block {_fmt(x_hi)} INF INF INF INF INF units box\n"
        f"fix             confl all addforce {_fmt(f)} 0.0 0.0 region rconfl\n"
        f"fix             confr all addforce {_fmt(-f)} 0.0 0.0 region rconfr\n"
        f"variable        sigx equal {_fmt(f)}*(count(all,rconfl)+count(all,rconfr))/(2*v_area_x)"
    )


def _stops_block(scene, P: float, stops: tuple, area_x: float, n_elo: int, n_ehi: int) -> str:
    """The stops of ``edges`` confinement: a wall (``fix wall/harmonic``, one
    per edge column, acting on that column only) that the column meets once
    its innermost particle has moved in by ``confinement_stop`` x Wx0 / 2, so
    that the edges close by at most that strain before they are held. Intact
    ice never reaches them (under P it moves in by P / E ~ 1e-5); ice that
    carries less than P (rubble) is held there, sigma_x then its reaction:
    without them, the demo's rubble (sigma_y 3-4 kPa) was squeezed under
    4.74 kPa until its edges crossed (eps_x +1.0 at 40 s, the kinetic energy
    rising as t^2). Their stiffness per particle is four beams' axial
    stiffness 4 E A / d0: a particle on the ice's side face has at most 8 of
    its 12 beams, so at a stop it is no stiffer than one inside the ice and
    the time step holds (a stiffness from the y boundary's S broke an
    unbreakable soft slab's beams in one step); the force rises over a
    quarter of the particle diameter (a particle behind a wall is a LAMMPS
    error), and the pressure alone presses a column in by P area_x / (n k).
    The spread stops (``confinement_spread_stop``) are the same walls on the
    columns' outer side, met once a column has moved out by that strain x
    Wx0 / 2: rubble whose own spreading pressure exceeds the confinement is
    held there (the ice shelf's 1 km rubble under 10.6 kPa spread to eps_x
    -0.16 by 280 s, its particles at ~1 m/s, and the run stopped on the
    beams' overshoot check at 450 s)."""
    from .bpm import beam_section

    x_in_lo, x_in_hi, wx0, x_out_lo, x_out_hi = stops
    rc = 0.25 * scene.d0
    k = 4.0 * scene.E * beam_section(scene.E, scene.nu, scene.w)["A"] / scene.d0
    text, left, right = "", [], []

    def wall(fix: str, group: str, face: str, x: float) -> str:
        # a particle already half the wall's reach inside it when the wall is made (moved that
        # far before the stops exist) would meet a force of order k rc at once: an error instead
        inside = x - 0.5 * rc if face == "xhi" else x + 0.5 * rc
        bound, op = ("xmax", ">") if face == "xhi" else ("xmin", "<")
        return (
            f'if              "$(bound({group},{bound})) {op} {_fmt(inside)}" then &\n'
            f"                \"print 'ERROR: a particle of {group} is at x = $(bound({group},{bound})) m, half the "
            f'reach of its stop {fix} inside it (x {op} {_fmt(inside)} m), as the stop is made\'" "quit 1"\n'
            f"fix             {fix} {group} wall/harmonic {face} {_fmt(x)} {_fmt(0.5 * k)} 1.0 {_fmt(rc)} units box\n"
        )

    if scene.confinement_stop is not None:
        move = 0.5 * scene.confinement_stop * wx0
        text += (
            f"# stops: each x-edge column may move in by {move:.4g} m (an x strain of {scene.confinement_stop:g}),\n"
            f"# pressed {max(P * area_x / n_elo, P * area_x / n_ehi) / k:.2g} m further by the pressure alone "
            "(4 beams' stiffness)\n"
            "# then it is held (ice that carries less than the pressure, e.g. rubble, is not squeezed\n"
            "# past them); sigma_x = the pressure less the stops' reaction\n"
            + wall("stopl", "exlo", "xhi", x_in_lo + move + rc)
            + wall("stopr", "exhi", "xlo", x_in_hi - move - rc)
        )
        left, right = ["f_stopl[1]"], ["f_stopr[1]"]
    if scene.confinement_spread_stop is not None:
        out = 0.5 * scene.confinement_spread_stop * wx0
        text += (
            f"# spread stops: each x-edge column may move out by {out:.4g} m (an x strain of "
            f"{scene.confinement_spread_stop:g}), then it is held\n"
            "# (rubble whose spreading pressure exceeds the confinement does not spread without end);\n"
            "# sigma_x adds their reaction\n"
            + wall("spreadl", "exlo", "xlo", x_out_lo - out - rc)
            + wall("spreadr", "exhi", "xhi", x_out_hi + out + rc)
        )
        left, right = left + ["f_spreadl[1]"], right + ["f_spreadr[1]"]
    # the force each wall takes from its column, +x positive: the high side's
    # walls less the low side's is twice the mean force the ice takes in x
    net = "+".join(right) + "".join(f"-{f}" for f in left)
    return text + f"variable        sigx equal {_fmt(P)}+({net})/(2*v_area_x)"


def _settle_confinement(scene, ice: "_Body", fp: "_Footprint", dt: float) -> str:
    """The edge pressure's fixes for the settling run too (``edges`` only):
    the ice settles under its confinement, so that the loading does not start
    with a step of P on its edges (10.6 kPa rang the tiny slab's sigma_y by
    +-5 kPa through its first rows, and settling under it still rings the
    plates over the speed ramp). The pressure rises as (1 - cos(pi t / T)) / 2
    over T = ``scene.pressure_ramp_seconds()``: a step of it at t = 0 rang the
    slab's in-plane modes past the end of the settling (``Scene.settle_seconds``
    says by how much). The loading block defines the same fixes again, constant
    (same IDs: LAMMPS replaces them)."""
    if scene.confinement != "edges" or scene.pressure == 0:
        return "# (no confining pressure while settling)"
    args = (scene.pressure, ice.ly_eff * ice.H, int(fp.elo.sum()), int(fp.ehi.sum()))
    ramp = scene.pressure_ramp_seconds()
    if ramp <= 0:
        return "# the ice settles under its confining pressure (the loading block keeps it)\n" + _edge_pressure_fixes(
            *args
        )
    return (
        f"# the ice settles under its confining pressure, which rises smoothly over {ramp:.4g} s\n"
        "# (a step of it rang the slab's in-plane modes past the settling); the loading block keeps it\n"
        f"variable        pramp equal ternary(step*{_fmt(dt)}<{_fmt(ramp)},"
        f"0.5*(1-cos(PI*step*{_fmt(dt)}/{_fmt(ramp)})),1)\n" + _edge_pressure_fixes(*args, scale="pramp")
    )


def _confinement_note(scene) -> str:
    """The header's line on the confinement: where it acts and why this pressure."""
    if scene.confinement == "held":
        return (
            "no pressure: the x-edge columns are held at their x from the start of the loading (plane strain\n"
            "#      in x), sigma_x their reaction; floating rubble under a pressure below its own\n"
            f"#      spreading pressure (~{scene.spreading_pressure:.3g} Pa here) spreads sideways, above it thickens"
        )
    where = (
        "on the x-edge columns from the start of the loading (a biaxial test)"
        if scene.confinement == "edges"
        else "on ice that leaves the original footprint (the study's rule)"
    )
    where = f"confining pressure {_fmt(scene.pressure)} Pa, {where}"
    if scene.confinement == "edges" and scene.confinement_stop is not None:
        where += f", with stops at an x strain of {scene.confinement_stop:g}"
    if scene.confinement == "edges" and scene.confinement_spread_stop is not None:
        where += f", spread stops at {scene.confinement_spread_stop:g}"
    if scene.confining_pressure is not None:
        return where + "; set by the user"
    return (
        where + ";\n#      the floating rubble's own spreading pressure rho_i g h (1 - rho_i/rho_w) / 2: at it a\n"
        "#      rubble layer of the ice's thickness neither spreads far nor is squeezed past the stops"
    )


def _energy_block(scene, every: int, path: str) -> str:
    """The energy tally (potential and kinetic energy to a file every ``every``
    steps), only when the scene asks for it."""
    if not scene.energy_tally:
        return ""
    return (
        "\n# energy tally (Scene.energy_tally): potential (beams, contacts, buoyancy) and "
        "kinetic energy, J\n"
        "compute         etally_pe all pe\n"
        "compute         etally_ke all ke\n"
        f"fix             etally all ave/time {every} 1 {every} c_etally_pe c_etally_ke file {path}"
    )


def _levels(scene, info) -> list[float]:
    """Checkpoint damage levels: ``scene.checkpoints`` are fractions of the
    starting damage (1 without porosity, else the fraction of beams written)."""
    d_init = info.n_bonds / max(1, info.n_bonds + info.n_bonds_left_out)
    return sorted({round(c * d_init, 4) for c in scene.checkpoints}, reverse=True)


def strain_levels(scene) -> list[str]:
    """The strain checkpoint levels (eps_y) as written in the deck and in the
    checkpoint names (``ckpt.e<level>.restart``)."""
    every = scene.checkpoint_strain_every
    if every is None:
        return []
    n = int(math.floor(scene.strain_max / every * (1 - 1e-9)))
    return [f"{k * every:.8f}".rstrip("0") for k in range(1, n + 1)]


@dataclass
class _Body:
    """The ice body of a scene and the lengths the deck needs (m)."""

    body: object  # lattice.Body
    H: float  # mean thickness
    lx_eff: float
    ly_eff: float
    h: float  # lattice layer spacing
    face_margin: float  # depth from an x or y face holding every layer's outer row


@dataclass
class _Footprint:
    """Where the loading acts: the y plates (outer particle rows, masks
    ``plo``/``phi``) and the x edges (outer columns, ``elo``/``ehi``), with
    their region bounds and starting separations (m)."""

    xmin: float
    xmax: float
    y_plo: float
    y_phi: float
    x_elo: float
    x_ehi: float
    plo: np.ndarray
    phi: np.ndarray
    elo: np.ndarray
    ehi: np.ndarray
    Ly0: float
    Wx0: float
    x_in_lo: float  # innermost x of the edge columns (where their stops are measured from)
    x_in_hi: float


@dataclass
class _Schedule:
    """Steps of the run: settling, the loading with its ramp, output intervals."""

    dt: float
    dt_reason: str
    settle: int
    t_ramp: float  # s
    load: int
    thermo: int
    restart_every: int

    @property
    def total(self) -> int:
        return self.settle + self.load


def write_scene(scene, out, deck_name: str = "in.lammps", replace: bool = False) -> DeckInfo:
    """Write the compression run of ``scene`` into folder ``out``: the data file
    ``ice.data``, the deck ``in.lammps`` (``cd out && lmp -in in.lammps``), the
    deck ``in.resume.lammps`` that continues from a restart file, the probe
    decks (:func:`pyhidem.probes.write_probes`), ``run.json`` (what ``pyhidem
    run`` needs, with the scene hash) and ``scene.json`` (every parameter). A
    folder holding another run's results is refused unless ``replace`` (which
    deletes them), and so is one holding files of pyhidem's names that pyhidem
    did not write (:meth:`pyhidem.folder.RunFolder.prepare`).

    Every line of the decks comes from one template of ``decks/`` or from one
    ``_*_block`` function here: ``compression`` (the run) holds
    ``compression_begin`` or ``compression_resume``, ``compression_physics``
    and ``loading``."""
    from .folder import RunFolder

    rf = RunFolder(out)
    rf.prepare(scene, replace=replace)
    before = set(rf._pyhidem_names_present())
    try:
        return _write_scene_files(scene, rf, deck_name)
    except BaseException:
        # a scene that fails half-way leaves no files of pyhidem's names behind: they would
        # make the folder look like another program's and refuse the next try
        for name in set(rf._pyhidem_names_present()) - before:
            if not name.endswith("/"):
                (rf.path / name).unlink(missing_ok=True)
        raise


def _write_scene_files(scene, rf, deck_name: str) -> DeckInfo:
    """The files of :func:`write_scene`, into the prepared folder ``rf``."""
    from .datafile import write_data
    from .folder import scene_json
    from .probes import ProbeContext, write_probes

    for sub in (rf.path, rf.restart_dir, rf.checkpoint_dir):
        sub.mkdir(parents=True, exist_ok=True)
    ice = _build_body(scene)
    diameter = scene.sphere_diameter
    margin = np.array([[0.3 * scene.lx + 2 * scene.d0] * 2, [2 * scene.d0] * 2, [max(ice.H, 5 * scene.d0)] * 2])
    info = write_data(
        rf.data_file,
        ice.body,
        margin=margin,
        diameter=diameter,
        bond_type=_bond_types(scene, len(ice.body.bonds)),
    )
    fp = _footprint(ice.body.positions, ice.face_margin)
    sch = _schedule(scene)
    if scene.dump_every:
        rf.dump_dir.mkdir(exist_ok=True)
    physics = render(
        "compression_physics",
        contacts=_contacts_block(scene),
        skin=0.1 * scene.d0,
        binsize=diameter + 0.1 * scene.d0,
        dt=sch.dt,
        floating=_floating_block(scene),
    ).rstrip()
    coeffs = _coeff_lines(scene)
    comm_cutoff = 1.35 * scene.d0
    # the loading block, shared by the main run, its resume deck and the probes
    load_vals = _loading_values(scene, ice, fp, sch, info)
    loading = (
        render("loading", rest="variable        rest equal v_restmain", **load_vals).rstrip()
        + _energy_block(scene, sch.thermo, rf.ENERGY)
    ).rstrip()
    deck_vals = _deck_values(scene, ice, sch, info, comm_cutoff)
    settle = _settle_confinement(scene, ice, fp, sch.dt)
    deck = _write_run_decks(rf, deck_name, scene, fp, sch, physics, coeffs, loading, settle, deck_vals)
    # the probes, each continuing a checkpoint (pyhidem/probes.py)
    probes = write_probes(
        rf.path,
        ProbeContext(
            scene=scene, load_vals=load_vals, coeffs=coeffs, physics=physics + "\n", comm_cutoff=comm_cutoff, dt=sch.dt
        ),
    )
    rf.run_json.write_text(json.dumps(_run_json(scene, deck_name, sch, info, probes), indent=1) + "\n")
    rf.scene_json.write_text(scene_json(scene))
    return DeckInfo(
        folder=rf.path,
        deck=deck,
        resume_deck=rf.resume_deck,
        data_file=rf.data_file,
        n_atoms=info.n_atoms,
        n_bonds=info.n_bonds,
        n_bonds_left_out=info.n_bonds_left_out,
        dt=sch.dt,
        dt_reason=sch.dt_reason,
        settle_steps=sch.settle,
        load_steps=sch.load,
        total_steps=sch.total,
    )


def _write_run_decks(
    rf,
    deck_name: str,
    scene,
    fp: _Footprint,
    sch: _Schedule,
    physics: str,
    coeffs: str,
    loading: str,
    settle_confinement: str,
    deck_vals: dict,
) -> Path:
    """The main deck (``compression`` around ``compression_begin``) and the
    resume deck (around ``compression_resume``); returns the main deck's path."""
    begin = render(
        "compression_begin",
        beam_style_args=_beam_style_args(scene, rf.BREAKS, sch.thermo, False),
        data_file=rf.DATA,
        y_plo=fp.y_plo,
        y_phi=fp.y_phi,
        x_elo=fp.x_elo,
        x_ehi=fp.x_ehi,
        physics=physics,
        beam_coeff=_beam_coeff(scene),
        coeffs=coeffs,
        settle_steps=sch.settle,
        settle_confinement=settle_confinement,
    )
    resume = render(
        "compression_resume",
        beam_style_args=_beam_style_args(scene, rf.BREAKS, sch.thermo, True),
        coeffs=coeffs,
        physics=physics,
    )
    deck = rf.path / deck_name
    deck.write_text(render("compression", deck_name=deck_name, begin=begin.rstrip(), loading=loading, **deck_vals))
    rf.resume_deck.write_text(
        render(
            "compression",
            deck_name=f"{rf.RESUME_DECK} -var restart_file FILE",
            begin=resume.rstrip(),
            loading=loading,
            **deck_vals,
        )
    )
    return deck


def _build_body(scene) -> _Body:
    """The floating ice body: a slab (uniform thickness), or an ice shelf whose
    thickness grows along x, each in hydrostatic balance with the water level
    at z = 0."""
    from .lattice import RasterBody, Slab

    frac = scene.rho_i / scene.rho_w
    p = scene.perturbation
    if scene.thickness_max is None:
        slab = Slab(
            lx=scene.lx,
            ly=scene.ly,
            thickness=scene.thickness,
            d0=scene.d0,
            rho=scene.rho_i,
            perturbation=p,
            porosity=scene.porosity,
            seed=scene.seed,
            orientation=scene.lattice_orientation,
        )
        # a particle the porosity cut loose from the body is not part of the ice: on its
        # edges it took the confinement or a plate's force and passed none of it on (a
        # corner particle with no beam left, porosity 0.3, was pushed in by the edge pressure
        # through the settling and met its stop as the loading began with 1.4e9 N, measured)
        body = slab.build().connected()
        # float at equilibrium: draft rho_i/rho_w of the thickness, then the spheres' own rest level
        body.positions[:, 2] -= frac * slab.thickness_eff
        _float_at_rest(body, scene)
        return _Body(body, slab.thickness_eff, slab.lx_eff, slab.ly_eff, slab.h, slab.face_margin)
    nx = max(2, int(math.ceil(scene.lx / scene.d0)) + 1)
    ny = max(2, int(math.ceil(scene.ly / scene.d0)) + 1)
    xs = np.linspace(0.0, scene.lx, nx)
    thick = scene.thickness + (scene.thickness_max - scene.thickness) * xs / scene.lx
    Hgrid = np.tile(thick, (ny, 1))
    raster = RasterBody(
        surface=(1 - frac) * Hgrid,
        base=-frac * Hgrid,
        dx=scene.lx / (nx - 1),
        dy=scene.ly / (ny - 1),
        d0=scene.d0,
        rho=scene.rho_i,
        perturbation=p,
        porosity=scene.porosity,
        seed=scene.seed,
    )
    body = raster.build().connected()
    _float_at_rest(body, scene)
    h = raster.h
    lx_eff, ly_eff = (float(np.ptp(body.positions[:, a])) + h for a in (0, 1))
    return _Body(body, float(thick.mean()), lx_eff, ly_eff, h, 0.5 * h)


def _float_at_rest(body, scene) -> tuple[float, float, float]:
    """Move ``body`` (equal spheres of ``scene.sphere_diameter``) rigidly -- a
    rise dz and small rotations about x (roll) and y (pitch) through its centre
    -- to where ``fix buoyancy``'s spherical caps float it at rest: the
    submerged fractions f(s) = s^2 (3 - 2 s) of its N spheres sum to
    N rho_i/rho_w, and their moments about the centre balance the weight's
    (water at z = 0). The continuum draft (rho_i/rho_w of each column's
    thickness) left the demo slab 2.1 cm above it: it heaved through the
    settling and the loading (period about 6 s, 5.4 kJ of kinetic energy at its
    peak). A raster body whose columns are a few particles thick floats
    tilted (the ice-shelf tiny scene with keels to 140 m: pitch 0.08 rad, its
    columns' particles do not match their continuum drafts): warned above
    0.01 rad. Returns (dz m, roll rad, pitch rad); zeros for a scene that does
    not float."""
    if not scene.floating:
        return (0.0, 0.0, 0.0)
    import warnings

    from scipy.optimize import fsolve

    p = body.positions.copy()
    centre = p.mean(axis=0)
    r = 0.5 * scene.sphere_diameter
    ratio = scene.rho_i / scene.rho_w

    def placed(v) -> np.ndarray:
        dz, ax, ay = v
        cx, sx, cy, sy = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay)
        rot = np.array([[cy, sx * sy, cx * sy], [0.0, cx, -sx], [-sy, sx * cy, cx * cy]])  # R_y(ay) R_x(ax)
        return centre + (p - centre) @ rot.T + np.array([0.0, 0.0, dz])

    def excess(v) -> list[float]:
        x = placed(v)
        s = np.clip((r - x[:, 2]) / (2.0 * r), 0.0, 1.0)
        e = s * s * (3.0 - 2.0 * s) / ratio - 1.0  # buoyancy over weight, less 1, per particle
        arm = (x - x.mean(axis=0)) / r
        return [float(e.mean()), float((arm[:, 0] * e).mean()), float((arm[:, 1] * e).mean())]

    sol, _, ier, msg = fsolve(excess, np.zeros(3), full_output=True, xtol=1e-12)
    if ier != 1 or max(abs(v) for v in excess(sol)) > 1e-9:
        raise RuntimeError(f"no floating rest position found for the body ({msg}); residuals {excess(sol)}")
    body.positions[:] = placed(sol)
    dz, roll, pitch = (float(v) for v in sol)
    if max(abs(roll), abs(pitch)) > 1e-2:
        warnings.warn(
            f"the ice body floats tilted at rest (roll {roll:.3g} rad, pitch {pitch:.3g} rad): its columns' "
            "particles do not match their hydrostatic drafts (columns a few particles thick); it is placed "
            "so, and bends under its own buoyancy",
            stacklevel=3,
        )
    return dz, roll, pitch


def _footprint(pos: np.ndarray, margin: float) -> _Footprint:
    """The plates and edges of the body at positions ``pos``: the particles within
    ``margin`` (m) of its outermost y and x, the outer row of every layer."""
    xmin, xmax = pos[:, 0].min(), pos[:, 0].max()
    ymin, ymax = pos[:, 1].min(), pos[:, 1].max()
    y_plo, y_phi = ymin + margin, ymax - margin
    x_elo, x_ehi = xmin + margin, xmax - margin
    plo, phi = pos[:, 1] < y_plo, pos[:, 1] > y_phi
    elo, ehi = pos[:, 0] < x_elo, pos[:, 0] > x_ehi
    return _Footprint(
        xmin,
        xmax,
        y_plo,
        y_phi,
        x_elo,
        x_ehi,
        plo,
        phi,
        elo,
        ehi,
        Ly0=pos[phi, 1].mean() - pos[plo, 1].mean(),
        Wx0=pos[ehi, 0].mean() - pos[elo, 0].mean(),
        x_in_lo=float(pos[elo, 0].max()),
        x_in_hi=float(pos[ehi, 0].min()),
    )


def _schedule(scene) -> _Schedule:
    """The time step (:func:`pyhidem.timestep.choose_timestep`) and the steps:
    settling, then loading to ``strain_max`` after a ramp of 5 y transits."""
    from .timestep import choose_timestep

    dt, _, reason = choose_timestep(scene)
    settle = int(math.ceil(scene.settle_seconds() / dt))
    t_ramp = 5.0 * scene.ly / scene.wave_speed
    load = int(math.ceil((scene.strain_max / scene.strain_rate + 0.5 * t_ramp) / dt))
    thermo = scene.thermo_every or max(1, (settle + load) // 200)
    restart_every = scene.restart_every or max(thermo, (settle + load) // 10)
    return _Schedule(dt, reason, settle, t_ramp, load, thermo, restart_every)


def _beam_style_args(scene, path: str, every: int, append: bool) -> str:
    """``bond_style hidem/beam``'s keywords: the break log (none without one)
    and ``overshoot 3`` (the templates say why)."""
    if not scene.break_log:
        return "overshoot 3"
    return f"{'log/append' if append else 'log'} {path} log/every {every} overshoot 3"


def _dumps_block(scene) -> str:
    """The per-atom dumps every ``scene.dump_every`` steps, or nothing."""
    if not scene.dump_every:
        return ""
    return (
        "compute         nb all nbond/atom\n"
        f"dump            atoms all custom {scene.dump_every} dumps/atoms.*.txt id mol x y z vx vy vz c_nb\n"
        "dump_modify     atoms sort id format float %.9g"
    )


def _loading_values(scene, ice: _Body, fp: _Footprint, sch: _Schedule, info) -> dict:
    """The values of the ``loading`` template (also the probes')."""
    return dict(
        strain_rate=scene.strain_rate,
        S=scene.boundary_stiffness,
        t_load=sch.settle * sch.dt,
        t_ramp=sch.t_ramp,
        Ly0=fp.Ly0,
        Wx0=fp.Wx0,
        area_y=ice.lx_eff * ice.H,
        area_x=ice.ly_eff * ice.H,
        dt=sch.dt,
        n_phi=int(fp.phi.sum()),
        n_plo=int(fp.plo.sum()),
        confinement=_confinement_block(
            scene,
            fp.xmin - 0.25 * ice.h,
            fp.xmax + 0.25 * ice.h,
            0.25 * ice.h,
            int(fp.elo.sum()),
            int(fp.ehi.sum()),
            ice.ly_eff * ice.H,
            (fp.x_in_lo, fp.x_in_hi, fp.Wx0, fp.xmin, fp.xmax),
        ),
        thermo=sch.thermo,
        n_left_out=info.n_bonds_left_out,
    )


def _deck_values(scene, ice: _Body, sch: _Schedule, info, comm_cutoff: float) -> dict:
    """The values of the ``compression`` template but its ``begin``/``loading``."""
    return dict(
        preset=scene.preset,
        size=scene.size,
        S=scene.boundary_stiffness,
        comm_cutoff=comm_cutoff,
        strain_rate=scene.strain_rate,
        confinement=_confinement_note(scene),
        rho_w=scene.rho_w,
        rho_i=scene.rho_i,
        n_atoms=info.n_atoms,
        d0=scene.d0,
        n_bonds=info.n_bonds,
        n_bonds_left_out=info.n_bonds_left_out,
        lx=ice.lx_eff,
        ly=ice.ly_eff,
        thickness=ice.H,
        dt=sch.dt,
        dt_reason=sch.dt_reason,
        dt_vs_hidem=f"{sch.dt / 1e-4:.2f}",
        settle_steps=sch.settle,
        load_steps=sch.load,
        strain_max=scene.strain_max,
        t_ramp=sch.t_ramp,
        restart_every=sch.restart_every,
        dumps=_dumps_block(scene),
        levels=" ".join(f"{c:.4g}" for c in _levels(scene, info)),
        elevels=" ".join(strain_levels(scene)),
        halt_every=scene.checkpoint_every or max(1, min(sch.thermo, 25)),
        total_steps=sch.total,
    )


def _run_json(scene, deck_name: str, sch: _Schedule, info, probes: dict) -> dict:
    """``run.json``: what :func:`pyhidem.runner.run`, the probes and the
    analysis read (steps, thermo columns and units, file names, scene hash)."""
    from .folder import RunFolder, scene_hash

    rf = RunFolder
    return {
        "deck": deck_name,
        "total_steps": sch.total,
        "dt_s": sch.dt,
        "settle_steps": sch.settle,
        "load_steps": sch.load,
        "n_atoms": info.n_atoms,
        "n_bonds": info.n_bonds,
        "n_bonds_left_out": info.n_bonds_left_out,
        "thermo_columns": {
            "step": "Step",
            "time": "v_simt",
            "damage": "v_damage",
            "sigma_x": "v_sigx",
            "sigma_y": "v_sigy",
            "eps_x": "v_epsx",
            "eps_y": "v_epsy",
            "breaks": "f_hidem_beam[1]",
        },
        "units": {"time": "s", "sigma_x": "Pa", "sigma_y": "Pa", "eps_x": "1", "eps_y": "1", "damage": "1"},
        "restart_glob": f"{rf.RESTART}/restart.*.restart",
        "resume_deck": rf.RESUME_DECK,
        "checkpoint_glob": f"{rf.CHECKPOINTS}/ckpt.*.restart",
        "break_log": rf.BREAKS,
        "probes": probes,
        "scene_hash": scene_hash(scene),
    }


def estimate(scene, atom_steps_per_core_s: float | None = None, ranks: int = 1) -> dict:
    """Particle count, steps and cost of ``scene`` without building it.

    The cost is at ``atom_steps_per_core_s`` atom-steps per core-second for
    the whole scene (beams, contacts, integration), by default the measured
    cost model at this particle count on ``ranks`` ranks
    (:mod:`pyhidem.costmodel`, from ``make bench``); so is the memory."""
    from . import costmodel
    from .lattice import particle_volume
    from .timestep import choose_timestep

    mean_h = scene.thickness if scene.thickness_max is None else 0.5 * (scene.thickness + scene.thickness_max)
    n = scene.lx * scene.ly * mean_h / particle_volume(scene.d0)
    dt, _, reason = choose_timestep(scene)
    steps = math.ceil(scene.settle_seconds() / dt) + math.ceil(scene.strain_max / scene.strain_rate / dt)
    rate = costmodel.throughput(n, ranks) if atom_steps_per_core_s is None else atom_steps_per_core_s
    core_hours = n * steps / rate / 3600.0
    return {
        "particles": int(round(n)),
        "bonds": int(round(6 * n)),
        "steps": int(steps),
        "dt_s": dt,
        "dt_reason": reason,
        "simulated_s": steps * dt,
        "core_hours": core_hours,
        "atom_steps_per_core_s": rate,
        "cost_source": "given"
        if atom_steps_per_core_s is not None
        else "; ".join(filter(None, [costmodel.describe(), costmodel.outside(n)])),
        "data_file_GB": n * 250e-9,
        "memory_GB": n * costmodel.memory_per_particle(n, ranks) / 1e9,
    }
