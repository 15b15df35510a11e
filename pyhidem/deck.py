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

__all__ = ["DECKS_DIR", "DeckInfo", "render", "template_names", "write_scene"]

_HERE = Path(__file__).resolve().parent
# decks/ of the source tree; the wheel ships a copy inside the package
DECKS_DIR = (_HERE.parent / "decks") if (_HERE.parent / "decks").is_dir() else (_HERE / "decks")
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
    text = path.read_text()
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
    if scene.beam_damping == 0:
        return base                     # no damping: the keyword (and its cost) left out
    gn, gs, gr, gt = scene.beam_damping_coefficients()
    return base + f" damp {gn:.6g} {gs:.6g} {gr:.6g} {gt:.6g}"


def _coeff_lines(scene) -> str:
    """``bond_coeff`` of every bond type: one, or one per strength class
    (``Scene.strength_weibull``), each with its own eps_c."""
    levels = scene.strength_levels()
    if len(levels) == 1:
        return f"bond_coeff      1 {_beam_coeff(scene)}"
    lines = [f"# {len(levels)} strength classes: eps_c Weibull (m = {scene.strength_weibull:g}) "
             f"quantiles, mean {scene.eps_c:g}"]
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
        return ("# --- contacts: off (Scene.contacts = False): no pair style, no neighbour "
                "lists for contacts")
    return ("# --- contacts: Hertz normal force with damping, Mindlin friction (upstream granular)\n"
            "pair_style      granular\n"
            f"pair_coeff      * * hertz/material {_fmt(scene.contact_modulus)} {_fmt(scene.restitution)} "
            f"{_fmt(scene.contact_nu)} tangential mindlin NULL 1.0 {_fmt(scene.friction)} damping tsuji")


def _floating_block(scene) -> str:
    """Gravity and buoyancy, or a note that the scene has neither."""
    if not scene.floating:
        return "# floating: off (Scene.floating = False): no gravity, no fix buoyancy"
    text = (f"fix             grav all gravity {_fmt(scene.g)} vector 0 0 -1\n"
            f"fix             float all buoyancy {_fmt(scene.rho_w)} {_fmt(scene.rho_i)} 0.0 "
            f"{_fmt(scene.g)} linear {_fmt(scene.water_drag)}")
    if scene.energy_tally:
        text += "\nfix_modify      float energy yes"
    return text


def _confinement_block(scene, x_lo: float, x_hi: float) -> str:
    """The confining pressure in x: a constant force P d0^2 (the pressure times
    the side area of one particle) on every particle past the footprint
    (``x < x_lo`` or ``x > x_hi``), through regions (no per-atom variable to
    evaluate each step); sigma_x counts them. Left out when P = 0."""
    if scene.confining_pressure == 0:
        return ("# confinement: off (confining_pressure = 0)\n"
                "variable        sigx equal 0.0")
    f = scene.confining_pressure * scene.d0 ** 2
    return (f"region          rconfl block INF {_fmt(x_lo)} INF INF INF INF units box\n"
            f"region          rconfr block {_fmt(x_hi)} INF INF INF INF INF units box\n"
            f"fix             confl all addforce {_fmt(f)} 0.0 0.0 region rconfl\n"
            f"fix             confr all addforce {_fmt(-f)} 0.0 0.0 region rconfr\n"
            f"variable        sigx equal {_fmt(f)}*(count(all,rconfl)+count(all,rconfr))/(2*v_area_x)")


def _energy_block(scene, every: int, path: str) -> str:
    """The energy tally (potential and kinetic energy to a file every ``every``
    steps), only when the scene asks for it."""
    if not scene.energy_tally:
        return ""
    return ("\n# energy tally (Scene.energy_tally): potential (beams, contacts, buoyancy) and "
            "kinetic energy, J\n"
            "compute         etally_pe all pe\n"
            "compute         etally_ke all ke\n"
            f"fix             etally all ave/time {every} 1 {every} c_etally_pe c_etally_ke file {path}")


def _levels(scene, info) -> list[float]:
    """Checkpoint damage levels: ``scene.checkpoints`` are fractions of the
    starting damage (1 without porosity, else the fraction of beams written)."""
    d_init = info.n_bonds / max(1, info.n_bonds + info.n_bonds_left_out)
    return sorted({round(c * d_init, 4) for c in scene.checkpoints}, reverse=True)


def write_scene(scene, out, deck_name: str = "in.lammps", replace: bool = False) -> DeckInfo:
    """Write the compression run of ``scene`` into folder ``out``: the data file
    ``ice.data``, the deck ``in.lammps`` (``cd out && lmp -in in.lammps``), the
    deck ``in.resume.lammps`` that continues from a restart file, ``run.json``
    (what ``pyhidem run`` needs, with the scene hash) and ``scene.json`` (every
    parameter). A folder holding another run's results is refused unless
    ``replace`` (which deletes them), and so is one holding files of pyhidem's
    names that pyhidem did not write (:meth:`pyhidem.folder.RunFolder.prepare`)."""
    from .datafile import write_data
    from .folder import RunFolder, scene_hash, scene_json
    from .lattice import RasterBody, Slab
    from .timestep import choose_timestep

    out = Path(out)
    RunFolder(out).prepare(scene, replace=replace)
    out.mkdir(parents=True, exist_ok=True)
    (out / "restart").mkdir(exist_ok=True)
    (out / "checkpoints").mkdir(exist_ok=True)
    p = scene.perturbation

    frac = scene.rho_i / scene.rho_w
    if scene.thickness_max is None:
        slab = Slab(lx=scene.lx, ly=scene.ly, thickness=scene.thickness, d0=scene.d0, rho=scene.rho_i,
                    perturbation=p, porosity=scene.porosity, seed=scene.seed)
        body = slab.build()
        H = slab.thickness_eff
        lx_eff, ly_eff, h = slab.lx_eff, slab.ly_eff, slab.h
        # float at equilibrium: draft rho_i/rho_w of the thickness, water level at z = 0
        body.positions[:, 2] -= frac * H
    else:
        # ice shelf: thickness growing along x, surface and base in hydrostatic balance
        nx = max(2, int(math.ceil(scene.lx / scene.d0)) + 1)
        ny = max(2, int(math.ceil(scene.ly / scene.d0)) + 1)
        xs = np.linspace(0.0, scene.lx, nx)
        thick = scene.thickness + (scene.thickness_max - scene.thickness) * xs / scene.lx
        Hgrid = np.tile(thick, (ny, 1))
        raster = RasterBody(surface=(1 - frac) * Hgrid, base=-frac * Hgrid, dx=scene.lx / (nx - 1),
                            dy=scene.ly / (ny - 1), d0=scene.d0, rho=scene.rho_i, perturbation=p,
                            porosity=scene.porosity, seed=scene.seed)
        body = raster.build()
        h = raster.h
        H = float(thick.mean())
        lx_eff = float(np.ptp(body.positions[:, 0])) + h
        ly_eff = float(np.ptp(body.positions[:, 1])) + h
    pos = body.positions
    margin = np.array([[0.3 * scene.lx + 2 * scene.d0] * 2, [2 * scene.d0] * 2,
                       [max(H, 5 * scene.d0)] * 2])
    info = write_data(out / "ice.data", body, margin=margin, diameter=scene.d0 * (1 - 2 * p),
                      bond_type=_bond_types(scene, len(body.bonds)))

    xmin, xmax = pos[:, 0].min(), pos[:, 0].max()
    ymin, ymax = pos[:, 1].min(), pos[:, 1].max()
    y_plo, y_phi = ymin + 0.5 * h, ymax - 0.5 * h
    x_elo, x_ehi = xmin + 0.5 * h, xmax - 0.5 * h
    plo, phi = pos[:, 1] < y_plo, pos[:, 1] > y_phi
    elo, ehi = pos[:, 0] < x_elo, pos[:, 0] > x_ehi
    Ly0 = pos[phi, 1].mean() - pos[plo, 1].mean()
    Wx0 = pos[ehi, 0].mean() - pos[elo, 0].mean()

    dt, _, reason = choose_timestep(scene)
    settle = int(math.ceil(scene.settle_seconds() / dt))
    t_ramp = 5.0 * scene.ly / scene.wave_speed
    load = int(math.ceil((scene.strain_max / scene.strain_rate + 0.5 * t_ramp) / dt))
    total = settle + load
    thermo = scene.thermo_every or max(1, total // 200)
    restart_every = scene.restart_every or max(thermo, total // 10)
    dumps = ""
    if scene.dump_every:
        dumps = ("compute         nb all nbond/atom\n"
                 f"dump            atoms all custom {scene.dump_every} dumps/atoms.*.txt id mol x y z vx vy vz c_nb\n"
                 "dump_modify     atoms sort id format float %.9g\n")
        (out / "dumps").mkdir(exist_ok=True)
    physics = render("compression_physics", contacts=_contacts_block(scene), skin=0.1 * scene.d0,
                     dt=dt, floating=_floating_block(scene))
    coeff = _beam_coeff(scene)
    coeffs = _coeff_lines(scene)
    begin = render("compression_begin", break_log="breaks.txt", thermo=thermo, data_file="ice.data",
                   y_plo=y_plo, y_phi=y_phi, x_elo=x_elo, x_ehi=x_ehi, physics=physics.rstrip(),
                   beam_coeff=coeff, coeffs=coeffs, settle_steps=settle)
    resume = render("compression_resume", break_log="breaks.txt", thermo=thermo, coeffs=coeffs,
                    physics=physics.rstrip())
    if not scene.break_log:
        # the templates name the log; a scene without one leaves the keywords out
        begin = begin.replace(f" log breaks.txt log/every {thermo}", "")
        resume = resume.replace(f" log/append breaks.txt log/every {thermo}", "")
    comm_cutoff = 1.35 * scene.d0
    # the loading block, shared by the main run, its resume deck and the probes
    load_vals = dict(strain_rate=scene.strain_rate, S=scene.boundary_stiffness, t_load=settle * dt,
                     t_ramp=t_ramp, Ly0=Ly0, Wx0=Wx0, area_y=lx_eff * H, area_x=ly_eff * H, dt=dt,
                     n_phi=int(phi.sum()), n_plo=int(plo.sum()),
                     confinement=_confinement_block(scene, xmin - 0.25 * h, xmax + 0.25 * h), thermo=thermo,
                     n_left_out=info.n_bonds_left_out)
    loading = render("loading", rest="variable        rest equal v_restmain", **load_vals)
    tally = _energy_block(scene, thermo, "energy.txt")
    deck_vals = dict(preset=scene.preset, size=scene.size, S=scene.boundary_stiffness,
                     comm_cutoff=comm_cutoff, strain_rate=scene.strain_rate,
                     P=scene.confining_pressure, rho_w=scene.rho_w, rho_i=scene.rho_i,
                     n_atoms=info.n_atoms, d0=scene.d0, n_bonds=info.n_bonds,
                     n_bonds_left_out=info.n_bonds_left_out, lx=lx_eff, ly=ly_eff, thickness=H, dt=dt,
                     dt_reason=reason, dt_vs_hidem=f"{dt / 1e-4:.2f}", settle_steps=settle,
                     load_steps=load, strain_max=scene.strain_max, t_ramp=t_ramp,
                     restart_every=restart_every, dumps=dumps.rstrip(),
                     levels=" ".join(f"{c:.4g}" for c in _levels(scene, info)),
                     halt_every=scene.checkpoint_every or max(1, min(thermo, 25)),
                     total_steps=total)
    deck = out / deck_name
    deck.write_text(render("compression", deck_name=deck_name, begin=begin.rstrip(),
                           loading=(loading.rstrip() + tally).rstrip(), **deck_vals))
    resume_deck = out / "in.resume.lammps"
    resume_deck.write_text(render("compression", deck_name="in.resume.lammps -var restart_file FILE",
                                  begin=resume.rstrip(), loading=(loading.rstrip() + tally).rstrip(),
                                  **deck_vals))
    # probes: G (fast, then hold) and eta (slow), each continuing a checkpoint
    (out / "probes").mkdir(exist_ok=True)
    transit = max(scene.lx, scene.ly) / scene.wave_speed
    probes = {}

    def write_probe(kind, rest, extra, probe_thermo, steps, settle_block, hold, purpose, instant=False):
        ploading = render("loading", rest=rest, **{**load_vals, "thermo": probe_thermo}).rstrip() + extra
        ploading = (ploading + _energy_block(scene, probe_thermo,
                                             f"probes/energy.{kind}.${{tag}}.txt")).rstrip()
        name = f"probe_{kind}.lammps"
        probe_log = (f" log probes/breaks.{kind}.${{tag}}.txt log/every {probe_thermo}"
                     if scene.break_log else "")
        (out / name).write_text(render(
            "probe", kind=kind, preset=scene.preset, size=scene.size, deck_name=name, purpose=purpose,
            dt=dt, comm_cutoff=comm_cutoff, coeffs=coeffs, physics=physics.rstrip(),
            loading=ploading, probe_log=probe_log, steps_ramp=steps, settle=settle_block, hold=hold,
            instant=(_instant_block(ploading, scene.probe_instant_strain) if instant
                     else "# (no instantaneous step)")))
        return name

    # G: hold at the checkpoint's boundary position (the stress of the loading
    # rate relaxes), move back (unloading: the damaged ice answers elastically and
    # breaks no more beams), hold again; each hold lets the stress settle under
    # viscous damping, critical for the slowest compression mode (omega = pi c /
    # L), which removes the elastic waves without changing the static states it
    # compares
    rate = -scene.probe_fast_factor * scene.strain_rate
    strain = scene.probe_fast_strain
    hold_steps = int(math.ceil(scene.probe_hold_transits * transit / dt))
    t_move = strain / abs(rate)
    ramp_steps = int(math.ceil(t_move / dt))
    t_hold = hold_steps * dt
    gamma = 2.0 * scene.particle_mass * math.pi * scene.wave_speed / max(scene.lx, scene.ly)
    hold = (f"fix             settle all viscous {gamma:.6g}\n"
            f"run             {hold_steps}\n"
            "unfix           settle")
    settle_block = (hold + "\n"
                    'print           "PROBE G held step $(step) t $(v_simt:%.10g) s sigx $(v_sigx:%.10g) '
                    'sigy $(v_sigy:%.10g) epsx $(v_epsx:%.10g) epsy $(v_epsy:%.10g)"')
    x = f"(v_simt-v_tck-{t_hold!r})"
    rest = (f"variable        tck equal $(step*{dt!r})\n"
            "variable        rest0 equal $(v_restmain)\n"
            f"variable        rest equal v_rest0+{rate!r}*ternary({x}<0,0,ternary({x}<{t_move!r},{x},{t_move!r}))")
    purpose = (f"G: the boundary moves back (unloads) by {strain:g} at {-rate:g} 1/s, then holds "
               f"for {hold_steps} steps ({scene.probe_hold_transits:g} elastic transits); "
               "G = delta(sigma_y - sigma_x)/delta(eps_y - eps_x), the damaged ice's elastic "
               "stiffness (unloading breaks no beams)")
    name = write_probe("G", rest, "", max(1, (ramp_steps + 2 * hold_steps) // 100), ramp_steps,
                       settle_block, hold, purpose, instant=True)
    probes["G"] = {"deck": name, "rate_1_per_s": rate, "strain": strain, "ramp_steps": ramp_steps,
                   "hold_steps": hold_steps, "hold_s": t_hold, "move_s": t_move,
                   "instant_strain": scene.probe_instant_strain}

    # eta (creep): the boundary holds the checkpoint's stress; an elastic solid
    # stops straining, ice that flows goes on at eps_dot = sigma / eta
    strain = scene.probe_creep_max_strain
    t_creep = scene.probe_creep_transits * transit
    creep_steps = int(math.ceil(t_creep / dt))
    probe_thermo = max(1, creep_steps // 200)
    rest = (f"variable        tck equal $(step*{dt!r})\n"
            "variable        rest0 equal $(v_restmain)\n"
            "variable        sigc equal $(v_S*(v_rest0-v_epsy_now))\n"
            "variable        epsy0 equal $(v_epsy_now)\n"
            "# the boundary's rest position follows the ice: sigma_y = S (rest - eps_y) = sigc\n"
            "variable        rest equal v_epsy+v_sigc/v_S")
    runaway = ("\n# stop early if the ice runs away under the held stress\n"
               f"fix             runaway all halt {probe_thermo} v_epsy > $(v_epsy0+{strain!r}) error continue")
    purpose = (f"eta (creep): the boundary holds the checkpoint's stress sigma_y for "
               f"{scene.probe_creep_transits:g} elastic transits (or until eps_y has grown by "
               f"{strain:g}); eta = (sigma_y - sigma_x)/((d/dt)(eps_y - eps_x)) over the second half")
    name = write_probe("eta", rest, runaway, probe_thermo, creep_steps, "# (creep: no hold)",
                       "# (creep: no hold)", purpose)
    probes["eta"] = {"deck": name, "kind": "creep", "creep_s": t_creep, "creep_steps": creep_steps,
                     "max_strain": strain}
    run = {"deck": deck_name, "total_steps": total, "dt_s": dt, "settle_steps": settle,
           "load_steps": load, "n_atoms": info.n_atoms, "n_bonds": info.n_bonds,
           "n_bonds_left_out": info.n_bonds_left_out,
           "thermo_columns": {"step": "Step", "time": "v_simt", "damage": "v_damage",
                              "sigma_x": "v_sigx", "sigma_y": "v_sigy", "eps_x": "v_epsx",
                              "eps_y": "v_epsy", "breaks": "f_hidem_beam[1]"},
           "units": {"time": "s", "sigma_x": "Pa", "sigma_y": "Pa", "eps_x": "1", "eps_y": "1",
                     "damage": "1"},
           "restart_glob": "restart/restart.*.restart", "resume_deck": "in.resume.lammps",
           "checkpoint_glob": "checkpoints/ckpt.d*.restart", "break_log": "breaks.txt",
           "probes": probes, "scene_hash": scene_hash(scene)}
    (out / "run.json").write_text(json.dumps(run, indent=1) + "\n")
    (out / "scene.json").write_text(scene_json(scene))
    return DeckInfo(folder=out, deck=deck, resume_deck=resume_deck, data_file=out / "ice.data",
                    n_atoms=info.n_atoms, n_bonds=info.n_bonds,
                    n_bonds_left_out=info.n_bonds_left_out, dt=dt, dt_reason=reason,
                    settle_steps=settle, load_steps=load, total_steps=total)


def _instant_block(ploading: str, strain: float) -> str:
    """Deck lines of the instantaneous stiffness G_inf (at the start of the G
    probe): the whole ice compressed along y by +strain and -strain in one
    affine step each (``displace_atoms ... ramp``; no time passes, no wave has
    to cross the domain), the internal (virial) stress of all particles taken
    in each state by a ``run 0``; G_inf = delta(sigma_y - sigma_x) / (2 strain),
    a central difference, over the volume that makes it the boundary's stress
    for a uniform state (the loaded area times the plates' distance). The
    positions are put back before the probe goes on.
    The probe's own thermo lines (from ``ploading``) are restored after it."""
    restore = "\n".join(ln for ln in ploading.splitlines() if ln.startswith(("thermo_style", "thermo_modify")))
    e = repr(float(strain))
    ramp = "displace_atoms  all ramp y $({k}*{e}*(v_ginf_yc-v_ginf_yl)) $(-{k}*{e}*(v_ginf_yh-v_ginf_yc)) " \
           "y ${{ginf_yl}} ${{ginf_yh}} units box"
    return "\n".join([
        f"# G_inf: the ice compressed along y by +-{strain:g} in one affine step each (no time",
        "# passes); internal (virial) stress of all particles over the loaded area x plate distance",
        "compute         ginf_sa all stress/atom NULL virial",
        "compute         ginf_sr all reduce sum c_ginf_sa[1] c_ginf_sa[2]",
        "variable        ginf_s equal (c_ginf_sr[1]-c_ginf_sr[2])/(v_area_y*v_Ly0)",
        "thermo_style    custom step v_simt v_ginf_s",
        "thermo_modify   format float %.15g",
        "variable        ginf_yl equal $(xcm(plo,y))",
        "variable        ginf_yh equal $(xcm(phi,y))",
        "variable        ginf_yc equal $(0.5*(v_ginf_yl+v_ginf_yh))",
        ramp.format(k="1", e=e),
        "run             0 post no",
        "variable        ginf_p equal $(v_ginf_s)",
        ramp.format(k="-2", e=e),
        "run             0 post no",
        "variable        ginf_m equal $(v_ginf_s)",
        ramp.format(k="1", e=e),
        f'print           "PROBE G inst strain {e} splus $(v_ginf_p:%.15g) sminus $(v_ginf_m:%.15g)"',
        "uncompute       ginf_sr",
        "uncompute       ginf_sa",
        restore])


def estimate(scene, atom_steps_per_core_s: float = 1.0e6) -> dict:
    """Particle count, steps and cost of ``scene`` without building it.

    The cost assumes ``atom_steps_per_core_s`` atom-steps per core-second for
    the whole scene (beams, contacts, integration; see bench/RESULTS.md)."""
    from .lattice import particle_volume
    from .timestep import choose_timestep

    mean_h = scene.thickness if scene.thickness_max is None else 0.5 * (scene.thickness + scene.thickness_max)
    n = scene.lx * scene.ly * mean_h / particle_volume(scene.d0)
    dt, _, reason = choose_timestep(scene)
    steps = math.ceil(scene.settle_seconds() / dt) + math.ceil(scene.strain_max / scene.strain_rate / dt)
    core_hours = n * steps / atom_steps_per_core_s / 3600.0
    return {"particles": int(round(n)), "bonds": int(round(6 * n)), "steps": int(steps), "dt_s": dt,
            "dt_reason": reason, "simulated_s": steps * dt, "core_hours": core_hours,
            "data_file_GB": n * 250e-9, "memory_GB": n * 2.5e-6}
