"""The probes: decks that continue a checkpoint, and what is read from their logs.

From every checkpoint of a compression run (a restart file written when the
damage d first fell below a level) the probes continue the run
(``decks/probe.lammps``, one deck per kind, written by :func:`write_probes`):

* ``G`` -- first **G_affine**: the whole ice compressed along y by
  +-``probe_instant_strain`` in one affine step each (the boundary does not
  move; the contacts' friction springs take the step up, :class:`AffineStep`)
  and ``delta(sigma_y - sigma_x) / (2 strain)`` from the internal (virial) stress.
  Every particle displaced with the mean strain is the Voigt (affine) bound:
  an **upper bound** of the stiffness, proportional to d by construction (it
  cannot show a drop). Then **G**, the study's stiffness: the boundary
  reverses and unloads the ice by a small strain over a few elastic transits
  (fast against the relaxation time eta/G, slow against an elastic transit),
  and ``G = delta(sigma_y - sigma_x) / delta(eps_y - eps_x)`` is the slope of
  stress against the ice's own strain over the ramp. Unloading breaks no beams
  and stops rubble from flowing, so the response is the elastic one; the
  amplitude is at most ``probe_G_fraction`` of the elastic range
  ``(sigma_y - sigma_x) / G_affine`` (rubble at its flow stress can be unloaded
  only that far before it flows back).
* ``eta`` and ``eta2`` -- **eta under slow loading**, as the study defines it:
  the boundary goes on loading at the scene's ``strain_rate`` (``eta``; or
  ``probe_eta_rate``) and at ``probe_eta_rate_factor`` times it (``eta2``),
  each until it has added ``probe_eta_strain`` (at least
  ``probe_eta_min_transits`` elastic transits); over the second half, ``eta =
  mean(sigma_y - sigma_x) / (d/dt)(eps_y - eps_x)`` from the ice's own strain
  rate when the stress is steady (it flows). Ice whose stress keeps rising
  elastically is still a solid: its eta is a lower bound (stress over strain
  rate at the window's end). Where the window shows neither, both go on
  (while d holds) for as long as the slower needs to add
  ``probe_eta_flow_strain``, and that window is judged the same way: rubble
  reaches its flow stress only after ~1e-3 of strain. The two rates give the
  rate exponent n of ``sigma ~ eps_dot^n`` (1: a Newtonian viscosity; 0: a
  flow stress, eta ~ 1/eps_dot). ``eta`` ends with an unloading from the state
  it reached (:func:`measure_G_tail`): G of flowing rubble, whose checkpoint
  state has no load to unload.
* x during every probe (``probe_x``): held by default (sigma_x the edge
  columns' reaction), or the run's confinement.
* ``creep`` (optional, ``probe_eta_kind = "creep"``, instead of ``eta``/``eta2``)
  -- the checkpoint's stress held: valid only where the ice is below its flow
  stress; where it runs away, the strain rate is the boundary's inertia and
  the probe is unresolved.

Every measurement is a :class:`Measurement`: a value in SI units, its status
(``resolved``, ``lower_bound``, ``upper_bound`` or ``unresolved``), a one-sigma
uncertainty and the reason for the status. A log is written under a temporary
name and moved into place when LAMMPS printed its end line.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "Measurement",
    "ProbeContext",
    "write_probes",
    "probe_kinds",
    "run_probes",
    "probe_table",
    "measure_G",
    "measure_G_affine",
    "measure_G_tail",
    "better_G",
    "within_voigt",
    "AffineStep",
    "measure_eta_rate",
    "measure_eta_creep",
    "RESOLVED",
    "LOWER_BOUND",
    "UPPER_BOUND",
    "UNRESOLVED",
    "END_MARKER",
]

RESOLVED, LOWER_BOUND, UPPER_BOUND, UNRESOLVED = "resolved", "lower_bound", "upper_bound", "unresolved"
END_MARKER = re.compile(r"^PROBE (\S+) end step", re.M)
_COLS = ("v_simt", "v_sigx", "v_sigy", "v_epsx", "v_epsy", "v_damage")


@dataclass
class Measurement:
    """One measured quantity (SI units) and what it is worth."""

    value: float
    status: str  # resolved | lower_bound | upper_bound | unresolved
    uncertainty: float = float("nan")  # one sigma, same unit as value
    reason: str = ""
    info: dict = field(default_factory=dict)

    @property
    def resolved(self) -> bool:
        return self.status == RESOLVED

    def to_dict(self) -> dict:
        return {
            "value": self.value,
            "status": self.status,
            "uncertainty": self.uncertainty,
            "reason": self.reason,
            **self.info,
        }


def unresolved(reason: str, value: float = float("nan"), **info) -> Measurement:
    return Measurement(value, UNRESOLVED, float("nan"), reason, info)


# ---------------------------------------------------------------------------- decks
@dataclass
class ProbeContext:
    """What the probe decks share with the main run (from :func:`pyhidem.deck.write_scene`)."""

    scene: object
    load_vals: dict  # values of decks/loading.lammps
    coeffs: str  # bond_coeff lines
    physics: str  # contacts, integrator, floating
    comm_cutoff: float
    dt: float


def probe_kinds(scene) -> tuple[str, ...]:
    """The probe decks a scene gets."""
    return ("G", "creep") if scene.probe_eta_kind == "creep" else ("G", "eta", "eta2")


def write_probes(out: Path, ctx: ProbeContext) -> dict:
    """Write ``probe_<kind>.lammps`` into ``out`` for every kind of
    :func:`probe_kinds`; return their settings for run.json."""
    from .deck import render

    scene, dt = ctx.scene, ctx.dt
    transit = max(scene.lx, scene.ly) / scene.wave_speed
    affine = AffineStep.of(ctx)
    specs = {"G": _G_spec, "eta": _eta_spec, "eta2": _eta_spec, "creep": _creep_spec}
    probes = {}
    for kind in probe_kinds(scene):
        rest, before, steps, purpose, spec = specs[kind](scene, kind, dt, transit)
        after = spec.pop("after", "# (nothing after the window)")
        thermo = max(1, steps // 200)
        vals = {**ctx.load_vals, "thermo": thermo}
        tau = scene.probe_x_hold_transits * transit
        if scene.probe_x == "held":
            vals["confinement"] = _held_x_block(tau)
        loading = render("loading", rest=rest, **vals).rstrip()
        if kind != "G":
            loading += (
                "\n# stop if the ice runs away (a safeguard: the boundary controls the strain)\n"
                f"fix             runaway all halt {thermo} v_epsy > $(v_epsy_now+"
                f"{spec['max_strain']!r}) error continue"
            )
        if scene.energy_tally:
            from .deck import _energy_block

            loading += _energy_block(scene, thermo, f"probes/energy.{kind}.${{tag}}.txt")
        name = f"probe_{kind}.lammps"
        probe_log = f" log probes/breaks.{kind}.${{tag}}.txt log/every {thermo}" if scene.break_log else ""
        before = before(loading, affine) if callable(before) else before
        if scene.probe_x == "held":
            before = _hold_lines(kind, rest, tau, dt) + "\n" + before
        after = after(loading, thermo, affine) if callable(after) else after
        (out / name).write_text(
            render(
                "probe",
                kind=kind,
                preset=scene.preset,
                size=scene.size,
                deck_name=name,
                purpose=purpose,
                dt=dt,
                comm_cutoff=ctx.comm_cutoff,
                coeffs=ctx.coeffs,
                physics=ctx.physics.rstrip(),
                loading=loading,
                probe_log=probe_log,
                steps=steps,
                before=before,
                after=after,
            )
        )
        # the most steps the deck can run: its window, the x hold, the extension and the tail
        hold = _hold_steps(tau, dt) if scene.probe_x == "held" else 0
        most = steps + hold + spec.pop("extra_steps", 0)
        probes[kind] = {"deck": name, "steps": steps, "max_steps": most, "thermo": thermo, "transit_s": transit, **spec}
    return probes


def _held_x_block(tau: float) -> str:
    """Deck lines of ``probe_x = held``, first part: the x-edge columns are
    brought to rest where the checkpoint left them moving, their x force set
    to -m v_x / tau (the x velocity decays as exp(-t/tau)); sigma_x is their
    reaction, the x force the ice puts on them (``fix setforce``'s vector holds
    the group's force before it is replaced), over the x-loaded area. An
    instant stop of rubble that spreads at ~0.05 m/s broke 9 % of the beams
    left in it (the 100 m scene at d = 0.144); over tau = 0.2 s, 0.5 %."""
    from .deck import HELD_SIGMA_X

    return (
        "# x held (Scene.probe_x = held): the x-edge columns first brought to rest over "
        f"tau = {tau:.3g} s (x velocity ~ exp(-t/tau)),\n"
        "# then held; sigma_x = their reaction (compressive positive) over the x-loaded area\n"
        f"variable        holdx atom -mass*vx/{tau!r}\n"
        "fix             confl exlo setforce v_holdx NULL NULL\n"
        "fix             confr exhi setforce v_holdx NULL NULL\n" + HELD_SIGMA_X
    )


def _hold_steps(tau: float, dt: float) -> int:
    """Steps of the x hold of ``probe_x = held``: 4 tau."""
    return int(math.ceil(4.0 * tau / dt))


def _hold_lines(kind: str, rest: str, tau: float, dt: float) -> str:
    """Deck lines of ``probe_x = held``, second part, before the probe proper:
    4 tau with the y boundary at its checkpoint rest position while the x
    edges come to rest, then the edges held exactly (velocity and force 0),
    the time origin and the probe's boundary law set anew, and a ``hold end``
    mark: the probe's measurements start there (:func:`probe_table`)."""
    steps = _hold_steps(tau, dt)
    again = [ln for ln in rest.splitlines() if ln.strip() and not ln.startswith("variable        rest0 ")]
    return "\n".join(
        [
            f"# the x edges come to rest: {steps} steps (4 tau) with the y boundary where the checkpoint left it",
            "variable        rest equal v_rest0",
            f"run             {steps}",
            "unfix           confl",
            "unfix           confr",
            "velocity        exlo set 0.0 NULL NULL units box",
            "velocity        exhi set 0.0 NULL NULL units box",
            "fix             confl exlo setforce 0.0 NULL NULL",
            "fix             confr exhi setforce 0.0 NULL NULL",
            "# the probe proper starts here: its time origin and boundary law anew",
            *again,
            f'print           "PROBE {kind} hold end step $(step) t $(v_simt:%.10g) s damage $(v_damage:%.10g)"',
        ]
    )


def _G_spec(scene, kind, dt, transit):
    t_ramp = scene.probe_G_transits * transit
    steps = int(math.ceil(t_ramp / dt))
    x = "(v_simt-v_tck)"
    rest = (
        f"variable        tck equal $(step*{dt!r})\n"
        "variable        rest0 equal $(v_restmain)\n"
        "# the unloading amplitude, set after G_affine below\n"
        "variable        gamp equal 0.0\n"
        "# the boundary's rest position moves back (unloads) by gamp over the ramp\n"
        f"variable        rest equal v_rest0-v_gamp*ternary({x}<{t_ramp!r},{x}/{t_ramp!r},1)"
    )
    e, frac, cap = scene.probe_instant_strain, scene.probe_G_fraction, scene.probe_fast_strain

    def before(loading, affine):
        amp = f"(({frac!r})*(v_sigy-v_sigx)/v_gaff)"
        return (
            affine.block(loading, e) + "\n"
            "variable        gaff equal $((v_ginf_p-v_ginf_m)/(2*" + repr(float(e)) + "))\n"
            f"# unload by at most {cap:g}, and by at most {frac:g} of the elastic range (sigma_y - sigma_x)/G_affine\n"
            f"variable        gamp equal $(ternary(v_gaff>0&&(v_sigy-v_sigx)>0,ternary({amp}<{cap!r},{amp},{cap!r}),{cap!r}))\n"  # noqa: E501
            'print           "PROBE G amplitude $(v_gamp:%.10g) ramp ' + repr(t_ramp) + ' s"\n'
            "# the ramp's rows start here (G_affine's steps took time on the probe's clock)\n"
            'print           "PROBE G ramp start step $(step) t $(v_simt:%.10g) s"'
        )

    purpose = (
        f"G: G_affine (affine step of +-{e:g}, the Voigt upper bound), then the boundary unloads by "
        f"at most {cap:g} (and {frac:g} of the elastic range) over {scene.probe_G_transits:g} elastic "
        "transits; G = slope of (sigma_y - sigma_x) against (eps_y - eps_x) over the ramp"
    )
    spec = {
        "ramp_s": t_ramp,
        "fit_from_s": scene.probe_G_skip_transits * transit,
        "max_strain": cap,
        "fraction": frac,
        "instant_strain": e,
    }
    return rest, before, steps, purpose, spec


def _eta_rate(scene, kind) -> float:
    r = scene.probe_eta_rate if scene.probe_eta_rate is not None else scene.strain_rate
    return r * (scene.probe_eta_rate_factor if kind == "eta2" else 1.0)


def _eta_window(scene, kind, transit) -> float:
    """s: the time in which the boundary adds ``probe_eta_strain`` at the
    probe's rate, at least ``probe_eta_min_transits`` elastic transits."""
    return max(scene.probe_eta_strain / _eta_rate(scene, kind), scene.probe_eta_min_transits * transit)


def _eta_spec(scene, kind, dt, transit):
    rate = _eta_rate(scene, kind)
    t_win = _eta_window(scene, kind, transit)
    # both rates extend for as long as the slower needs for probe_eta_flow_strain: rubble
    # switched from the run's confinement to held x settles over a time (~2 s in the
    # demo), not over a strain
    t_flow = max(t_win, scene.probe_eta_flow_strain / min(rate, _eta_rate(scene, "eta")))
    steps = int(math.ceil(t_win / dt))
    ext = int(math.ceil((t_flow - t_win) / dt))
    rest = (
        f"variable        tck equal $(step*{dt!r})\n"
        "variable        rest0 equal $(v_restmain)\n"
        f"# the boundary goes on loading at {rate:g} 1/s\n"
        f"variable        rest equal v_rest0+{rate!r}*(v_simt-v_tck)"
    )
    tol = scene.probe_d_tolerance
    before = (
        "# d may fall by at most the probe's tolerance: past it the flow extension stops\n"
        f"variable        dstop equal $(v_damage-{tol!r})"
    )
    tail = kind == "eta"
    tail_cap = 2.0 * t_flow  # the longest each of the tail's unloadings may ramp
    purpose = (
        f"eta ({kind}): the boundary goes on loading at {rate:g} 1/s for {t_win:.4g} s "
        f"({t_win / transit:.3g} elastic transits), then on to {t_flow:.4g} s (a strain of "
        f"{rate * t_flow:g}, rubble's way to its flow stress) while d holds; eta = "
        "mean(sigma_y - sigma_x) / (d/dt)(eps_y - eps_x) over a window's second half where the stress is "
        "steady (flow), a lower bound where it rises elastically (a solid)"
        + ("; then the boundary unloads (G of the flowing state)" if tail else "")
    )

    def after(loading, thermo, affine):
        lines = [
            'print           "PROBE eta window end step $(step) t $(v_simt:%.10g) s damage $(v_damage:%.10g)"',
            f"# flow extension to {t_flow:.4g} s (a strain of {rate * t_flow:.3g}), stopped once d falls past dstop",
            f"fix             dhold all halt {thermo} v_damage < ${{dstop}} error continue",
            f"run             {ext}",
            "unfix           dhold",
            'print           "PROBE eta flow end step $(step) t $(v_simt:%.10g) s damage $(v_damage:%.10g)"',
        ]
        if tail:
            lines += _tail_lines(scene, loading, dt, tail_cap, affine)
        return "\n".join(lines)

    spec = {
        # the flow extension, and the eta probe's tail (two unloadings of at most 2 t_flow each)
        "extra_steps": ext + (2 * int(math.ceil(tail_cap / dt)) if tail else 0),
        "rate_1_per_s": rate,
        "window_s": t_win,
        "flow_s": t_flow,
        "max_strain": rate * t_flow + scene.probe_eta_max_strain,
        "after": after,
    }
    if tail:
        spec.update(
            tail_transits=scene.probe_G_transits,
            tail_skip_transits=scene.probe_G_skip_transits,
            tail_fraction=scene.probe_G_tail_fraction,
        )
    return rest, before, steps, purpose, spec


def _tail_lines(scene, loading: str, dt: float, cap_s: float, affine: AffineStep) -> list[str]:
    """Deck lines of the eta probe's tail: where d held through the flow
    extension, G_affine of the flowing state, then the boundary unloads by
    ``probe_G_tail_fraction`` (sigma_y - sigma_x)/G_affine (at most
    ``probe_fast_strain``) over ``probe_G_transits`` transits at the speed
    sqrt(G_affine/rho_i) of that state (rubble carries waves far slower than
    intact ice): G of the flowing state, where the G probe from the
    checkpoint cannot see it (rubble at rest under the run's confinement).
    Where that unloading lowered the stress by less than a tenth (rubble,
    whose G is far below G_affine), a second one, 3 x as large and at most
    ``probe_G_tail_max_strain``, follows: a larger unloading bounds G more
    tightly (ice is not unloaded that far: under the signed criterion less
    compression breaks beams)."""
    frac, n = scene.probe_G_tail_fraction, scene.probe_G_transits
    e, cap, cap2 = scene.probe_instant_strain, scene.probe_fast_strain, scene.probe_G_tail_max_strain

    def amplitude(name: str, f: float, c: float, stress: str) -> str:
        a = f"(({f!r})*{stress}/v_gaff)"
        return f"variable        {name} equal $(ternary(v_gaff>0&&{stress}>0,ternary({a}<{c!r},{a},{c!r}),0))"

    def ramp(k: str, gamp: str) -> list[str]:
        return [
            f"variable        restp{k} equal $(v_rest)",
            f"variable        tck{k} equal $(v_simt)",
            f"variable        rest equal v_restp{k}-v_{gamp}*ternary((v_simt-v_tck{k})<v_tramp2,"
            f"(v_simt-v_tck{k})/v_tramp2,1)",
        ]

    return [
        'if              "$(v_damage) < ${dstop}" then "jump SELF tail_skip"',
        "# the tail: G of the flowing state (read by pyhidem.probes.measure_G_tail)",
        affine.block(loading, e),
        "variable        gaff equal $((v_ginf_p-v_ginf_m)/(2*" + repr(float(e)) + "))",
        "variable        s1 equal $(v_sigy-v_sigx)",
        amplitude("gamp", frac, cap, "v_s1"),
        f"# {n:g} transits at sqrt(G_affine/rho_i), at most {cap_s:.4g} s",
        f"variable        tr2 equal {n!r}*v_Ly0/sqrt(ternary(v_gaff>0,v_gaff,1.0)/{scene.rho_i!r})",
        f"variable        tramp2 equal $(ternary(v_tr2<{cap_s!r},v_tr2,{cap_s!r}))",
        *ramp("2", "gamp"),
        f"variable        tsteps equal $(ceil(v_tramp2/{dt!r}))",
        'print           "PROBE eta tail start step $(step) t $(v_simt:%.10g) s amplitude $(v_gamp:%.10g) '
        'ramp $(v_tramp2:%.10g) s"',
        "run             ${tsteps}",
        "# the stress fell by less than a tenth: a second unloading, 3 x as large",
        "variable        s2 equal $(v_sigy-v_sigx)",
        'if              "${s2} < $(0.9*v_s1)" then "jump SELF tail_skip"',
        amplitude("gamp3", 3.0 * frac, cap2, "v_s2"),
        *ramp("3", "gamp3"),
        'print           "PROBE eta tail2 start step $(step) t $(v_simt:%.10g) s amplitude $(v_gamp3:%.10g) '
        'ramp $(v_tramp2:%.10g) s"',
        "run             ${tsteps}",
        "label           tail_skip",
    ]


def _creep_spec(scene, kind, dt, transit):
    t_win = _eta_window(scene, "eta", transit)
    steps = int(math.ceil(t_win / dt))
    rest = (
        f"variable        tck equal $(step*{dt!r})\n"
        "variable        rest0 equal $(v_restmain)\n"
        "variable        sigc equal $(v_S*(v_rest0-v_epsy_now))\n"
        "# the boundary's rest position follows the ice: sigma_y = S (rest - eps_y) = sigc\n"
        "variable        rest equal v_epsy+v_sigc/v_S"
    )
    purpose = (
        f"creep: the boundary holds the checkpoint's stress for {t_win:.4g} s "
        f"(or until eps_y has grown by {scene.probe_eta_max_strain:g})"
    )
    spec = {"window_s": t_win, "max_strain": scene.probe_eta_max_strain}
    return rest, "# (no step before the window)", steps, purpose, spec


#: steps over which each affine step of G_affine is passed to the contacts' history
#: (measured on the demo's rubble: G_affine within 0.6 % of 1,000 steps' at 20)
AFFINE_HISTORY_STEPS = 20


@dataclass(frozen=True)
class AffineStep:
    """What G_affine's deck lines need from the main run: its ``bond_coeff``
    lines (beams may not break while the contacts take up the step), its
    integrator's ``fix`` line (given an empty group while the particles are
    held in place, then restored) and the time step (s)."""

    coeffs: str
    nve: str
    dt: float

    @classmethod
    def of(cls, ctx: ProbeContext) -> AffineStep:
        nve = re.search(r"^fix\s+nve\s.*$", ctx.physics, re.M)
        if nve is None:
            raise ValueError("the run's physics has no 'fix nve ...' line for G_affine to turn off and on")
        return cls(ctx.coeffs, nve.group(0), ctx.dt)

    def block(self, ploading: str, strain: float) -> str:
        """Deck lines of G_affine: the whole ice compressed along y by +strain
        and -strain in one affine step each (``displace_atoms ... ramp``), the
        internal (virial) stress of all particles taken in each state by a
        ``run 0``, over the loaded area times the plates' distance.

        A contact's tangential spring (Mindlin friction) lives in LAMMPS's
        contact history, which moves only when a time step integrates the
        pair's relative velocity: a bare ``displace_atoms`` leaves it where it
        was, so in rubble held by friction that step reads 0.77-0.80 of the
        affine stiffness (measured on the demo's rubble) and is no upper bound
        of G. So each step is also passed to the history: the integrator over no
        particle, beams unbreakable, every particle given the step's affine velocity for
        :data:`AFFINE_HISTORY_STEPS` steps (positions held), then its own
        velocities back before the stress is read. The positions are put back
        (the contacts that slipped at their friction limit stay slipped), the
        probe's clock ``tck`` moved on by the steps taken (no boundary moves
        meanwhile) and the probe's own thermo lines restored."""
        restore = "\n".join(ln for ln in ploading.splitlines() if ln.startswith(("thermo_style", "thermo_modify")))
        e, n = repr(float(strain)), AFFINE_HISTORY_STEPS
        ramp = (
            "displace_atoms  all ramp y $({k}*{e}*(v_ginf_yc-v_ginf_yl)) $(-({k})*{e}*(v_ginf_yh-v_ginf_yc)) "
            "y ${{ginf_yl}} ${{ginf_yh}} units box"
        )
        coeff_lines = [ln for ln in self.coeffs.splitlines() if ln.startswith("bond_coeff")]
        unbreakable = [
            re.sub(r"\sbreak\s+\S+", " break no", ln) if re.search(r"\sbreak\s", ln) else ln + " break no"
            for ln in coeff_lines
        ]

        def step(k: str) -> list[str]:
            return [
                ramp.format(k=k, e=e),
                f"variable        ginf_k equal {k}",
                "velocity        all set 0.0 v_ginf_vy 0.0 units box",
                "set             group all omega 0.0 0.0 0.0",
                f"run             {n} post no",
                "velocity        all set v_ginf_v1 v_ginf_v2 v_ginf_v3 units box",
                "set             group all omega v_ginf_w1 v_ginf_w2 v_ginf_w3",
            ]

        return "\n".join(
            [
                f"# G_affine: the ice compressed along y by +-{strain:g} in one affine step each, which the",
                f"# contacts' tangential springs take up over {n} steps with the particles held in place (no",
                "# integrator, beams unbreakable); the Voigt upper bound; virial stress of all particles",
                "# over the loaded area x plate distance",
                "compute         ginf_sa all stress/atom NULL virial",
                "compute         ginf_sr all reduce sum c_ginf_sa[1] c_ginf_sa[2]",
                "variable        ginf_s equal (c_ginf_sr[1]-c_ginf_sr[2])/(v_area_y*v_Ly0)",
                "thermo_style    custom step v_simt v_ginf_s",
                "thermo_modify   format float %.15g",
                "variable        ginf_yl equal $(xcm(plo,y))",
                "variable        ginf_yh equal $(xcm(phi,y))",
                "variable        ginf_yc equal $(0.5*(v_ginf_yl+v_ginf_yh))",
                "fix             ginf_v all store/state 0 vx vy vz omegax omegay omegaz",
                *(f"variable        ginf_v{c} atom f_ginf_v[{c}]" for c in (1, 2, 3)),
                *(f"variable        ginf_w{c} atom f_ginf_v[{c + 3}]" for c in (1, 2, 3)),
                f"variable        ginf_vy atom -v_ginf_k*{e}*(y-v_ginf_yc)/({n}*dt)",
                "# the integrator over no particle (the positions are held; LAMMPS warns with none)",
                "group           ginf_held empty",
                "unfix           nve",
                re.sub(r"^fix\s+nve\s+\S+", "fix             ginf_nve ginf_held", self.nve),
                *unbreakable,
                *step("1"),
                "run             0 post no",
                "variable        ginf_p equal $(v_ginf_s)",
                *step("-2"),
                "run             0 post no",
                "variable        ginf_m equal $(v_ginf_s)",
                *step("1"),
                f'print           "PROBE G inst strain {e} splus $(v_ginf_p:%.15g) sminus $(v_ginf_m:%.15g)"',
                *coeff_lines,
                "unfix           ginf_nve",
                self.nve,
                "group           ginf_held delete",
                "unfix           ginf_v",
                "# the checkpoint's forces again (fix outputs such as sigma_x are read next)",
                "run             0 post no",
                "uncompute       ginf_sr",
                "uncompute       ginf_sa",
                f"# the probe's clock moves on by the {3 * n} steps the affine steps took",
                f"variable        tck equal $(v_tck+{3 * n}*{self.dt!r})",
                restore,
            ]
        )


# ---------------------------------------------------------------------------- running
def checkpoints(folder: Path, pattern: str | None = None) -> list[tuple[str, Path]]:
    """(level tag, path) of every checkpoint of a run folder: damage levels
    (``d0.9``, d descending) first, then strain levels (``e0.0005``, eps_y
    ascending), i.e. in the order the run reaches them when d falls steadily.
    ``pattern``: run.json's ``checkpoint_glob`` (None: the folder's own)."""
    from .folder import RunFolder

    if pattern is None:
        pattern = RunFolder(folder).checkpoint_glob()
    out = []
    for path in Path(folder).glob(pattern):
        m = re.search(r"ckpt\.([de][0-9.]+?)\.restart$", path.name)
        if m:
            out.append((m.group(1), path))
    return sorted(out, key=lambda x: level_order(x[0]))


def level_order(tag: str) -> tuple[bool, float]:
    """Sort key of a checkpoint's level tag: damage levels (``d0.9``) by d
    descending, then strain levels (``e0.0005``) by eps_y ascending."""
    return (tag[0] == "e", (1 if tag[0] == "e" else -1) * float(tag[1:]))


def select_levels(found: list[tuple[str, Path]], levels, folder) -> list[tuple[str, Path]]:
    """The (tag, path) pairs of ``found`` whose tag is in ``levels`` (all of
    them if ``levels`` is None); a ValueError names any level not found."""
    if levels is None:
        return found
    unknown = sorted(set(levels) - {t for t, _ in found})
    if unknown:
        raise ValueError(f"{folder}: no checkpoint for level(s) {unknown}; have {[t for t, _ in found]}")
    return [(t, p) for t, p in found if t in levels]


def log_path(folder: Path, kind: str, tag: str) -> Path:
    """The log of probe ``kind`` from checkpoint ``tag``, in the folder's ``probes/``."""
    from .folder import RunFolder

    return RunFolder(folder).probe_dir / f"{kind}.{tag}.log"


def is_complete(path: Path, kind: str) -> bool:
    """True when the log holds the probe's end line (LAMMPS finished it)."""
    return path.exists() and any(m == kind for m in END_MARKER.findall(path.read_text()))


def run_probes(
    folder,
    np: int = 1,
    levels=None,
    progress=print,
    jobs: int = 1,
    source: str = "restart",
    lmp=None,
    launcher: str = "mpiexec",
    report_every: float = 0.0,
) -> list[Path]:
    """Run every probe of run.json from every checkpoint of the run in
    ``folder`` (or the checkpoints named in ``levels``, e.g. ``["d0.9"]``);
    return the logs.

    ``source``: ``"restart"`` (the restart checkpoints) or ``"data"`` (their
    data-file form, written by :func:`pyhidem.portable.write_data_checkpoints`,
    which any LAMMPS version reads). ``lmp``, ``launcher``: the LAMMPS to run
    and its MPI launcher, as :func:`pyhidem.launch.launch_command` takes them
    (default the wheel's).

    ``jobs`` probes run at the same time, each on ``np`` MPI ranks. Each log is
    written as ``<name>.part`` and moved into place once LAMMPS printed its end
    line, so a failed probe never replaces an earlier good log. A failed probe
    raises :class:`~pyhidem.launch.LammpsError` after the others have finished;
    a folder with no checkpoints, or a level it does not have, is an error.

    ``progress`` (a callable taking a line, or None): with ``report_every``
    0 it gets a line as each probe starts and one as each ends (``probes:
    k/n done ..., elapsed, ETA``); with ``report_every`` > 0 s only the ends'
    lines, at most that often (the first and the last always), for long
    batches in a log (:class:`pyhidem.progress.BatchLines`)."""
    from concurrent.futures import ThreadPoolExecutor

    from .folder import RunFolder
    from .launch import run_deck
    from .progress import BatchLines

    rf = RunFolder(folder)
    folder = rf.path
    if isinstance(jobs, bool) or int(jobs) < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    run = rf.require_run()
    kinds = list(run.get("probes", {}))
    decks = {kind: run["probes"][kind]["deck"] for kind in kinds}
    if source == "restart":
        found = checkpoints(folder, rf.checkpoint_glob(run))
        if not found:
            raise FileNotFoundError(f"{folder}: no checkpoints to probe (run `pyhidem run {folder}` first)")
    elif source == "data":
        from .portable import data_checkpoints, data_deck

        found = data_checkpoints(folder)
        if not found:
            raise FileNotFoundError(
                f"{folder}: no data checkpoints to probe (write them with `pyhidem datafiles {folder}`, "
                "with the LAMMPS that wrote the restart files)"
            )
        decks = {kind: data_deck(folder, name) for kind, name in decks.items()}
    else:
        raise ValueError(f"source must be 'restart' or 'data', got {source!r}")
    found = select_levels(found, levels, folder)
    rf.probe_dir.mkdir(exist_ok=True)
    tasks = [(kind, tag, ckpt) for tag, ckpt in found for kind in kinds]
    batch = BatchLines(len(tasks), progress, interval=report_every) if progress else None

    def one(task):
        kind, tag, ckpt = task
        final = log_path(folder, kind, tag)
        part = final.with_name(final.name + ".part")
        if progress and not report_every:
            progress(f"probe {kind} from {ckpt.name}")
        if batch is not None:
            batch.started(f"{kind} from {tag}")
        run_deck(
            None,
            folder,
            np=np,
            name=decks[kind],
            log=part.relative_to(folder),
            variables={"ckpt": ckpt.relative_to(folder), "tag": tag},
            lmp=lmp,
            launcher=launcher,
        )
        if not is_complete(part, kind):
            raise RuntimeError(f"{part}: the probe ended without its end line (log kept as .part)")
        os.replace(part, final)
        if batch is not None:
            batch.done(f"{kind} from {tag}")
        return final

    beating = batch.heartbeat() if batch is not None and report_every > 0 else contextlib.nullcontext()
    with beating:
        if int(jobs) == 1:
            return [one(t) for t in tasks]
        with ThreadPoolExecutor(max_workers=int(jobs)) as pool:
            futures = [pool.submit(one, t) for t in tasks]
            errors = [f.exception() for f in futures if f.exception() is not None]
    if errors:
        raise errors[0]
    return [f.result() for f in futures]


# ---------------------------------------------------------------------------- reading
# where a probe's own rows start: the end of the x hold, and the G ramp's start (after G_affine)
_HOLD_END = re.compile(r"^PROBE \S+ (?:hold end|ramp start) step \S+ t (\S+) s", re.M)


def probe_table(log_path) -> dict[str, np.ndarray]:
    """Thermo rows of a probe log (columns ``Step`` and the loading's), runs
    joined; from the last ``hold end`` (x held) or ``ramp start`` (the G
    probe's unloading) mark on: the probe proper."""
    from .dumps import merge_thermo, parse_thermo

    text = Path(log_path).read_text()
    blocks = [b for b in parse_thermo(text) if all(c in b for c in _COLS)]
    if not blocks:
        raise ValueError(f"{log_path}: no probe thermo rows with columns {_COLS}")
    t = merge_thermo(blocks, _COLS)
    out = {c: np.asarray(t[c], dtype=float) for c in ("Step",) + _COLS}
    hold = _HOLD_END.findall(text)
    if hold:
        keep = out["v_simt"] >= float(hold[-1]) - 1e-12
        out = {c: v[keep] for c, v in out.items()}
    return out


#: the largest lateral strain |eps_x| at a checkpoint for its probes to measure the
#: biaxial test: twice the largest axial strain the presets load to (1 %). Beyond it
#: the ice has spread (or been pushed together) sideways more than it was compressed:
#: the confinement did not hold it, its width, thickness and the areas the stresses
#: are taken over are off from the test's by that much, and what the probes measure
#: is that state's response, not the ice's under its confinement (measured: the demo's
#: rubble spread 24-53 % against its 1.06 kPa, with the x edges pushed as particles or
#: moved as one piston face alike; the 1 km shelf's free edge particles crossed its
#: rubble, eps_x +3.3)
LATERAL_STRAIN_MAX = 0.02


def checkpoint_lateral_strain(log_path) -> float:
    """eps_x of the checkpoint a probe continued: the first thermo row of its log
    (before any x hold), nan when the log has none."""
    from .dumps import parse_thermo

    blocks = [b for b in parse_thermo(Path(log_path).read_text()) if len(b.get("v_epsx", ()))]
    return float(blocks[0]["v_epsx"][0]) if blocks else float("nan")


def unconfined(m: Measurement, eps_x: float) -> Measurement:
    """``m`` made unresolved because the checkpoint's lateral strain ``eps_x``
    exceeds :data:`LATERAL_STRAIN_MAX` (what was measured is kept in its info)."""
    what = "spread sideways" if eps_x < 0 else "been pushed together sideways"
    reason = (
        f"the confinement did not hold the ice: at the checkpoint it had {what} by |eps_x| = {abs(eps_x):.3g} "
        f"(more than {LATERAL_STRAIN_MAX:g}, twice the presets' largest axial strain), so its width, thickness "
        "and stress areas were off from the biaxial test's by that much: the probe measured that state, not "
        "the ice under its confinement"
    )
    info = {**m.info, "eps_x_at_checkpoint": eps_x, "value_as_measured": m.value, "status_as_measured": m.status}
    return unresolved(reason, **info)


_INSTANT = re.compile(r"^PROBE G inst strain (\S+) splus (\S+) sminus (\S+)", re.M)


def measure_G_affine(log_path) -> Measurement:
    """G_affine (Pa) of a G-probe log: the affine (Voigt) bound, an upper
    bound of the stiffness, ``(s_plus - s_minus) / (2 strain)``."""
    m = _INSTANT.findall(Path(log_path).read_text())
    if not m:
        return unresolved("the log has no affine step (a probe deck from before G_affine)")
    strain, sp, sm = (float(x) for x in m[-1])
    if not strain > 0:
        raise ValueError(f"{log_path}: affine step of strain {strain} (must be > 0)")
    return Measurement(
        (sp - sm) / (2.0 * strain),
        UPPER_BOUND,
        float("nan"),
        "every particle displaced with the mean strain (Voigt bound): an upper bound of "
        "the stiffness, proportional to d by construction",
        {"strain": strain},
    )


def _ar1_factor(resid: np.ndarray) -> float:
    """sqrt((1 + r1)/(1 - r1)): the inflation of a standard error for
    correlated neighbouring residuals (AR(1))."""
    if resid.size < 4 or not np.std(resid) > 0:
        return 1.0
    r1 = float(np.corrcoef(resid[:-1], resid[1:])[0, 1])
    r1 = min(max(r1, 0.0), 0.99)
    return math.sqrt((1 + r1) / (1 - r1))


def _line(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """(slope, intercept, standard error of the slope, AR(1)-inflated)."""
    A = np.vstack([x, np.ones_like(x)]).T
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - A @ coef
    dof = max(1, x.size - 2)
    sxx = float(((x - x.mean()) ** 2).sum())
    se = math.sqrt(float(resid @ resid) / dof / sxx) if sxx > 0 else float("inf")
    return float(coef[0]), float(coef[1]), se * _ar1_factor(resid)


def _damage(t: dict) -> dict:
    """d at the probe's start and how far it fell during the probe (absolute,
    fraction of all beams)."""
    d0 = float(t["v_damage"][0])
    return {"d_start": d0, "d_change": d0 - float(t["v_damage"][-1])}


def measure_G(log_path, spec: dict, d_tolerance: float = 0.0025, max_nonlinearity: float = 0.25) -> Measurement:
    """G (Pa) of a G-probe log: the slope of ``sigma_y - sigma_x`` against
    ``eps_y - eps_x`` over the unloading ramp (from ``fit_from_s`` to
    ``ramp_s`` of ``spec``, run.json's G entry).

    Resolved when the unloading is elastic: the slopes of the fit window's two
    halves agree within ``max_nonlinearity``, d fell by at most
    ``d_tolerance`` (absolute: unloading should break nothing), the ice stayed in compression, and it moved
    sideways less than it was unloaded. The uncertainty is the larger of the
    slope's standard error and half the difference of the halves."""
    return _G_of_table(probe_table(log_path), spec, d_tolerance, max_nonlinearity, "unloading ramp")


_MARK = re.compile(
    r"^PROBE \S+ (window end|flow end|tail start|tail2 start) step \S+ t (\S+) s(?: amplitude (\S+) ramp (\S+) s)?",
    re.M,
)


def _marks(log_path) -> dict[str, tuple[float, ...]]:
    """The phase marks of an eta log: name -> (time, amplitude, ramp) (s; the
    last two only for the tail)."""
    return {m[0]: tuple(float(v) for v in m[1:] if v) for m in _MARK.findall(Path(log_path).read_text())}


def _rows(t: dict, keep: np.ndarray) -> dict:
    return {c: v[keep] for c, v in t.items()}


def measure_G_tail(log_path, spec: dict, d_tolerance: float = 0.0025, max_nonlinearity: float = 0.25) -> Measurement:
    """G (Pa) of the tail of an ``eta`` log: the unloading from the state the
    slow loading reached (flowing rubble), judged as :func:`measure_G` judges
    the G probe; where a second, larger unloading followed (the first lowered
    the stress by less than a tenth), it is judged too and the better of the
    two is taken (a value, else the lower upper bound). Unresolved when the
    log has no tail (d fell during the flow extension, or a probe deck from
    before the tail)."""
    marks = _marks(log_path)
    if "tail start" not in marks:
        return unresolved(
            "no unloading after the slow loading (d fell past the tolerance during it, or a "
            "probe deck from before the tail)"
        )
    t = probe_table(log_path)
    t0, amp, ramp = marks["tail start"]
    t1 = marks.get("tail2 start", (np.inf,))[0]
    first = _tail_ramp(
        _rows(t, (t["v_simt"] >= t0 - 1e-12) & (t["v_simt"] <= t1 + 1e-12)),
        spec,
        amp,
        ramp,
        d_tolerance,
        max_nonlinearity,
        "unloading after the slow loading (the flowing state)",
    )
    if first.resolved or "tail2 start" not in marks:
        return first
    _, amp2, ramp2 = marks["tail2 start"]
    second = _tail_ramp(
        _rows(t, t["v_simt"] >= t1 - 1e-12),
        spec,
        amp2,
        ramp2,
        d_tolerance,
        max_nonlinearity,
        "a second, larger unloading after the slow loading",
    )
    return better_G(first, second, "the first unloading", "the second unloading")


def within_voigt(G: Measurement, G_aff: Measurement, k_sigma: float = 3.0) -> Measurement:
    """``G`` made unresolved where it is resolved but lies more than ``k_sigma``
    uncertainties above ``G_aff``: with x held the affine step strains the ice
    as the unloading does, so G_affine (the Voigt bound) is an upper bound of
    the elastic G, and a G above it measured something else (the ice's
    inertia, a window off the ramp), not the stiffness."""
    if not (G.resolved and G_aff.status == UPPER_BOUND and math.isfinite(G_aff.value)):
        return G
    excess = G.value - G_aff.value
    if not excess > k_sigma * G.uncertainty:
        return G
    return unresolved(
        f"G = {G.value:.3g} +- {G.uncertainty:.2g} Pa lies {excess / G.uncertainty:.1f} sigma above "
        f"G_affine = {G_aff.value:.3g} Pa, its upper bound with x held (the Voigt bound): the unloading "
        "measured more than the ice's elastic response, not G",
        G.value,
        **G.info,
    )


def better_G(a: Measurement, b: Measurement, a_name: str, b_name: str) -> Measurement:
    """Of two measurements of one G (``a`` not resolved): ``b`` if it is
    resolved or a lower upper bound, else ``a``. The one taken records the
    other (``info``, and in its reason where it is not a value)."""
    take_b = b.resolved or (b.status == UPPER_BOUND and not (a.status == UPPER_BOUND and a.value <= b.value))
    kept, other, other_name = (b, a, a_name) if take_b else (a, b, b_name)
    kept.info[other_name] = f"{other.status}: {other.reason}"
    if not kept.resolved:
        kept.reason += f"; {other_name}: {other.status}: {other.reason}"
    return kept


def _tail_ramp(
    rows: dict, spec: dict, amp: float, ramp: float, d_tolerance: float, max_nonlinearity: float, method: str
) -> Measurement:
    if not amp > 0:
        return unresolved("the tail did not unload (no compressive stress to unload from)", **_damage(rows))
    sub = {"fit_from_s": ramp * spec["tail_skip_transits"] / spec["tail_transits"], "ramp_s": ramp}
    return _G_of_table(rows, sub, d_tolerance, max_nonlinearity, method)


def _G_of_table(t: dict, spec: dict, d_tolerance: float, max_nonlinearity: float, method: str) -> Measurement:
    time = t["v_simt"] - t["v_simt"][0]
    sig = t["v_sigy"] - t["v_sigx"]
    ey, ex = t["v_epsy"] - t["v_epsy"][0], t["v_epsx"] - t["v_epsx"][0]
    eps = ey - ex
    win = (time >= spec["fit_from_s"] * (1 - 1e-9)) & (time <= spec["ramp_s"] * (1 + 1e-9))
    info = {"method": method, **_damage(t), "ramp_s": spec["ramp_s"]}
    if win.sum() < 32:
        return unresolved(f"{int(win.sum())} thermo rows on the ramp (need 32)", **info)
    idx = np.nonzero(win)[0]
    h = idx.size // 2

    def slope(rows):
        """d sigma / d eps over ``rows``: the ratio of the two rates, each fitted
        through the elastic ringing (robust where sigma and eps ring out of phase)."""
        r_eps, u_eps = _rate_fit(time[rows], eps[rows])
        r_sig, u_sig = _rate_fit(time[rows], sig[rows])
        g = r_sig / r_eps if r_eps else float("nan")
        return g, abs(g) * math.hypot(u_sig / r_sig if r_sig else 0.0, u_eps / r_eps if r_eps else 0.0)

    G, se = slope(idx)
    G1, G2 = slope(idx[:h])[0], slope(idx[h:])[0]
    deps_y, deps_x = float(ey[idx[-1]] - ey[idx[0]]), float(ex[idx[-1]] - ex[idx[0]])
    r_sx, r_sy = _rate_fit(time[idx], t["v_sigx"][idx])[0], _rate_fit(time[idx], t["v_sigy"][idx])[0]
    info.update(
        G_first_half=G1,
        G_second_half=G2,
        strain=float(eps[idx[-1]] - eps[idx[0]]),
        lateral_ratio=abs(deps_x / deps_y) if deps_y else float("inf"),
        # x held: the reaction's share of the unloading (an elastic solid's Poisson ratio)
        sigma_x_ratio=r_sx / r_sy if r_sy else float("nan"),
    )
    nonlin = abs(G1 - G2) / abs(G) if G else float("inf")
    unc = max(se, 0.5 * abs(G1 - G2))
    if info["d_change"] > d_tolerance:
        return unresolved(
            f"beams broke during the unloading: d fell by {info['d_change']:.4f} (tolerance {d_tolerance:g})", G, **info
        )
    if not deps_y < 0:
        return unresolved("the ice did not unload along y (eps_y did not fall on the ramp)", G, **info)
    if info["lateral_ratio"] > 1.0:
        return unresolved(
            f"the ice moved sideways {info['lateral_ratio']:.2f} x as much as it was unloaded "
            "(rubble rearranging, not an elastic response)",
            G,
            **info,
        )
    if not float(sig[idx[-1]]) > 0:
        return unresolved("unloaded out of compression (sigma_y - sigma_x <= 0 at the ramp's end)", G, **info)
    r_sig, _, rms = _rate_fit_rms(time[idx], sig[idx])
    change = abs(r_sig) * float(time[idx[-1]] - time[idx[0]])
    info.update(stress_change_Pa=change, stress_fluctuation_Pa=rms)
    if not change > 2.0 * rms:
        strain = abs(info["strain"])
        why = (
            f"the unloading by {strain:.3g} changed the stress by {change:.3g} Pa, within its fluctuations "
            f"({rms:.3g} Pa rms beyond the line and the ringing)"
        )
        if strain > 0 and float(sig[idx[0]]) > 0:
            # no elastic response stands out: a stiffer one would have; G <= (change + 2 rms) / strain
            return Measurement(
                (change + 2.0 * rms) / strain,
                UPPER_BOUND,
                float("nan"),
                why + ": G is at most (change + 2 rms) / strain",
                info,
            )
        return unresolved(why + ": no elastic response stands out", G, **info)
    if not G > 0:
        return unresolved(f"G = {G:.3g} Pa is not a stiffness", G, **info)
    if nonlin > max_nonlinearity:
        return unresolved(
            f"the unloading is not linear: slopes {G1:.3g} and {G2:.3g} Pa over the two "
            f"halves of the ramp (differ by {nonlin:.0%}, tolerance {max_nonlinearity:.0%})",
            G,
            **info,
        )
    return Measurement(
        G, RESOLVED, unc, f"linear elastic unloading by {info['strain']:.3g} over {spec['ramp_s']:.3g} s", info
    )


def _rate_fit(t: np.ndarray, eps: np.ndarray) -> tuple[float, float]:
    """(rate, uncertainty) of ``eps(t)``, 1/s: a least-squares line plus the
    elastic ringing (a sinusoid at the dominant frequency of the detrended
    signal, its amplitude allowed to drift linearly in time), the standard
    error inflated for correlated residuals."""
    return _rate_fit_rms(t, eps)[:2]


def _rate_fit_rms(t: np.ndarray, eps: np.ndarray) -> tuple[float, float, float]:
    """:func:`_rate_fit` and the rms of what the line and the ringing leave."""
    t = t - t[0]
    n = len(t)

    def fit(omega):
        cols = [np.ones(n), t]
        if omega:
            s_, c_ = np.sin(omega * t), np.cos(omega * t)
            cols += [s_, c_, t * s_, t * c_]
        A = np.vstack(cols).T
        coef, *_ = np.linalg.lstsq(A, eps, rcond=None)
        resid = eps - A @ coef
        return float(resid @ resid), coef, A, resid

    omega = 0.0
    if n >= 16 and t[-1] > 0:
        lin = eps - np.polyval(np.polyfit(t, eps, 1), t)
        spec = np.abs(np.fft.rfft(lin * np.hanning(n)))
        freqs = np.fft.rfftfreq(n, d=t[-1] / (n - 1))
        k = int(np.argmax(spec[1:])) + 1
        if freqs[k] * t[-1] >= 1.0:  # at least one period in the window
            grid = 2 * np.pi * np.linspace(max(freqs[k - 1], 0.5 / t[-1]), freqs[min(k + 1, len(freqs) - 1)], 41)
            omega = min(grid, key=lambda w: fit(w)[0])
            if fit(omega)[0] > 0.9 * fit(0.0)[0]:  # no ringing worth fitting
                omega = 0.0
    ssr, coef, A, resid = fit(omega)
    dof = max(1, n - A.shape[1])
    cov = np.linalg.pinv(A.T @ A) * (ssr / dof)
    se = float(np.sqrt(max(cov[1, 1], 0.0)))
    return float(coef[1]), se * _ar1_factor(resid), float(np.sqrt(ssr / n))


#: the eta probe's verdicts: a flow loads at most STEADY x G_ref per unit strain, a solid at least
#: ELASTIC x G_ref (between them a transient); see :func:`measure_eta_rate`
STEADY, ELASTIC = 0.1, 0.5
#: a flow's stress over the extension may differ from the window's by this factor at most (the
#: window's own flow test allows a change of half its mean stress)
FLOW_LASTS_FACTOR = 1.5
#: the most a flow over the extension may change its stress over its second half (a fraction
#: of the mean) to be taken where the window's steady stress was a pause on the way to it:
#: half the flow test's 50 % (measured: the demo's rubble at eps_y 6e-3 held its 3.7 kPa within
#: 3 % after a 1.4 kPa pause; sea-ice-rate's at 4e-3 still rose 38 %, at 1.3 kPa against the
#: 2.3 kPa the same rubble flowed at one level later)
PAUSED_FLOW_STEADY = 0.25
#: a solid's loading modulus may exceed G_affine (the Voigt bound, x held) by this factor at most:
#: the solids measured loaded at 0.23-1.00 of it, the avalanche's ringing at 5.9x (bench/FINDINGS.md)
VOIGT_SLACK = 1.5


def measure_eta_rate(
    log_path,
    spec: dict,
    G_ref: float,
    d_tolerance: float = 0.01,
    steady: float = STEADY,
    elastic: float = ELASTIC,
    G_upper: float = float("nan"),
) -> Measurement:
    """eta (Pa s) of a rate-controlled probe log (``eta``/``eta2``): over the
    window's second half, the ice's own strain rate (fitted through the
    elastic ringing), the stress and its loading modulus M = (d sigma/dt) /
    (d eps/dt), compared with the stiffness ``G_ref`` (G where resolved, else
    G_affine, an upper bound):

    * resolved (flow): M <= ``steady`` G_ref, the stress no longer follows the
      strain (and changed by less than half its mean; in a body with no
      stiffness at all, G_ref <= 0: the stress changed by less than
      ``steady``); eta = mean stress / strain rate, its uncertainty from the
      rate's and the stress's, plus half the stress change over the half window;
    * lower bound (a solid): M >= ``elastic`` G_ref, the stress rose
      elastically through the window; eta >= stress at the window's end /
      strain rate; but no faster than :data:`VOIGT_SLACK` times ``G_upper``
      (G_affine with x held, the Voigt bound: no elastic loading of this body
      is stiffer; a stress rising faster is a transient, e.g. an avalanche's
      ringing, and unresolved);
    * unresolved: d fell by more than ``d_tolerance`` (absolute), the probe
      stopped early (the strain ran to its stop), the ice did not strain or
      was not in compression, it strained at less than 0.2 or more than 5
      times the imposed rate (it moves on its own, not under the loading), or
      M lies between the two (a transient).

    The window is the first ``window_s``; where it is unresolved and the log
    goes on (the flow extension, to ``flow_s``, while d held), the whole
    extension is judged the same way, and its result is taken unless it is
    unresolved too (then both reasons are given). A flow in the window must
    last through the extension: where the ice broke on within it (d fell past
    the tolerance), the window caught the flat top of the stress before a
    failure (unresolved); where the stress then rose elastically, it is a
    solid (the extension's lower bound); where the extension flows at a
    stress more than :data:`FLOW_LASTS_FACTOR` times off the window's, the
    window caught a pause of a reloading on its way to the flow stress: the
    extension's flow where it held its stress within
    :data:`PAUSED_FLOW_STEADY`, else unresolved (:func:`_paused_then`). A
    solid in the window is judged over the extension too
    (:func:`_solid_then`): a flow there is eta, a solid there the tighter
    bound, anything else leaves the window's bound."""
    t = probe_table(log_path)
    marks = _marks(log_path)
    first_end = marks.get("window end", (np.inf,))[0]
    first = _eta_of_table(
        _rows(t, t["v_simt"] <= first_end + 1e-12), spec, spec["window_s"], G_ref, d_tolerance, steady, elastic, G_upper
    )
    if "flow end" not in marks or not spec.get("flow_s", 0) > spec["window_s"]:
        return first
    flow = _eta_of_table(
        _rows(t, t["v_simt"] <= marks["flow end"][0] + 1e-12),
        spec,
        spec["flow_s"],
        G_ref,
        d_tolerance,
        steady,
        elastic,
        G_upper,
    )
    if first.status == LOWER_BOUND:
        return _solid_then(first, flow, spec, d_tolerance)
    if first.status == RESOLVED:
        # a flow must last: steady over the window but broken on within the extension is the
        # peak before a failure (the stress is momentarily flat there), not a steady flow
        if flow.info.get("d_change", 0.0) > d_tolerance:
            return unresolved(
                f"the stress was steady over the {spec['window_s']:.3g} s window, but the ice broke "
                f"on within the {spec['flow_s']:.3g} s extension (d fell by {flow.info['d_change']:.4f}, "
                f"tolerance {d_tolerance:g}): a peak before failure, not a steady flow",
                first.value,
                **first.info,
            )
        if flow.status == RESOLVED:
            ratio = flow.value / first.value
            if not 1.0 / FLOW_LASTS_FACTOR <= ratio <= FLOW_LASTS_FACTOR:
                return _paused_then(first, flow, ratio, spec)
            first.info["confirmed_over_s"] = spec["flow_s"]
            first.info["extension_eta_Pa_s"] = flow.value
            return first
        if flow.status == LOWER_BOUND:
            flow.reason = (
                f"{flow.reason} (the {spec['window_s']:.3g} s window looked steady: a pause of the "
                "loading, e.g. a local yield, not a flow)"
            )
            return flow
        return unresolved(
            f"steady over the {spec['window_s']:.3g} s window, but over the {spec['flow_s']:.3g} s "
            f"extension: {flow.reason}",
            first.value,
            **first.info,
        )
    flow.info["window_unresolved_because"] = first.reason
    if flow.status == UNRESOLVED:
        return unresolved(
            f"{first.reason}; over the {spec['flow_s']:.3g} s extension: {flow.reason}", flow.value, **flow.info
        )
    flow.reason += f" (over the {spec['flow_s']:.3g} s extension; the {spec['window_s']:.3g} s window: {first.reason})"
    return flow


def _paused_then(first: Measurement, flow: Measurement, ratio: float, spec: dict) -> Measurement:
    """A stress steady over the window (``first``) whose extension flows at
    ``ratio`` times its eta, outside :data:`FLOW_LASTS_FACTOR`: the window
    caught a pause on the way (a rubble reloading from rest). The
    extension's flow is eta where its own second half held its stress within
    :data:`PAUSED_FLOW_STEADY` (a probe that showed one false plateau must
    show its flow twice as steady as the flow test asks); otherwise
    unresolved, with both values."""
    change = flow.info["stress_change_Pa"] / flow.info["stress_Pa"]
    if abs(change) <= PAUSED_FLOW_STEADY:
        flow.reason = (
            f"{flow.reason} (over the {spec['flow_s']:.3g} s extension; the {spec['window_s']:.3g} s window's "
            f"steady stress, eta {first.value:.3g} Pa s, {1 / ratio:.2g} x this, was a pause on the way to "
            f"this flow, which held within {PAUSED_FLOW_STEADY:.0%})"
        )
        flow.info["window_pause_eta_Pa_s"] = first.value
        return flow
    return unresolved(
        f"the stress was steady over the {spec['window_s']:.3g} s window (eta {first.value:.3g} Pa s), "
        f"but over the {spec['flow_s']:.3g} s extension it flowed at {ratio:.3g} x that "
        f"(eta {flow.value:.3g} Pa s; a flow lasts within {FLOW_LASTS_FACTOR:g}x), and its stress still "
        f"changed {change:+.0%} over its second half (a flow after a false plateau must hold within "
        f"{PAUSED_FLOW_STEADY:.0%}): the window caught the stress on its way to the flow stress, not a "
        "steady flow",
        first.value,
        **first.info,
        extension_eta_Pa_s=flow.value,
    )


def _solid_then(first: Measurement, flow: Measurement, spec: dict, d_tolerance: float) -> Measurement:
    """A solid over the window (``first``, a lower bound), then the extension
    (``flow``): where the ice went on to flow steadily with its beams intact
    (d fell by at most a quarter of ``d_tolerance``, the G probe's: a
    reloading reached its flow stress) that flow is eta; where it went on
    loading elastically, the extension's end gives the tighter bound;
    otherwise (it broke on, a solid's plateau while its beams break, or a
    transient) the window's bound stands, as measured over the window at one
    damage."""
    if flow.status == LOWER_BOUND and flow.value <= first.value:  # no tighter: the window's stands
        return first
    if flow.status == RESOLVED and flow.info["d_change"] > 0.25 * d_tolerance:
        flow = unresolved(
            f"the stress levelled off over the extension while d fell by {flow.info['d_change']:.4f} (more "
            f"than {0.25 * d_tolerance:g}): a solid's plateau as its beams break, not a flow",
            flow.value,
            **flow.info,
        )
    if flow.status == UNRESOLVED:
        first.info["extension_unresolved_because"] = flow.reason
        first.reason += f" (the {spec['flow_s']:.3g} s extension gives no tighter bound: {flow.reason})"
        return first
    what = "a reloading that reached its flow stress" if flow.status == RESOLVED else "a tighter bound"
    flow.reason += (
        f" (over the {spec['flow_s']:.3g} s extension; the {spec['window_s']:.3g} s window loaded elastically "
        f"to eta >= {first.value:.3g} Pa s: {what})"
    )
    flow.info["window_lower_bound_Pa_s"] = first.value
    return flow


def eta_over_strain(
    log_path,
    spec: dict,
    strain: float,
    G_ref: float,
    d_tolerance: float = 0.01,
    G_upper: float = float("nan"),
) -> Measurement:
    """eta (Pa s) of a rate probe's log judged over the span in which the
    boundary added ``strain`` (``strain`` / the probe's rate, from the probe's
    start), as :func:`measure_eta_rate` judges its window; unresolved where the
    log (window and flow extension) ends before that span, or where the span is
    shorter than the probe's window (its fewest elastic transits)."""
    span = strain / spec["rate_1_per_s"]
    longest = max(spec["window_s"], spec.get("flow_s", 0.0))
    if not spec["window_s"] * (1.0 - 1e-6) <= span <= longest * (1.0 + 1e-6):
        return unresolved(
            f"a strain of {strain:.3g} takes {span:.3g} s at {spec['rate_1_per_s']:.3g} 1/s, outside the "
            f"probe's {spec['window_s']:.3g} s window to {longest:.3g} s"
        )
    t = probe_table(log_path)
    end = t["v_simt"][0] + span
    return _eta_of_table(_rows(t, t["v_simt"] <= end + 1e-12), spec, span, G_ref, d_tolerance, STEADY, ELASTIC, G_upper)


def _strain_judged(m: Measurement) -> float:
    """The strain the boundary added over the span a rate probe's eta was judged over."""
    return m.info.get("rate_imposed_1_per_s", float("nan")) * m.info.get("window_s", float("nan"))


def equal_strain_pair(logs, specs, pair, G_ref, d_tolerance=0.01, G_upper=float("nan")):
    """The two rates' eta (``pair`` = (eta, eta2), their ``logs`` and
    ``specs``) judged over the same added strain, for the rate exponent; or
    None where no strain has both resolved.

    A rubble's stress still rises slowly with strain while it flows (by 6-42 %
    over an extension's second half in sea-ice-rate), and the extensions last the same
    time at both rates, i.e. 4x the strain at the faster one: comparing one
    rate's window with the other's extension confounds that hardening with the
    rate. Both must be resolved on their own (every check of
    :func:`measure_eta_rate`); then the strains of each probe's window and flow
    extension are tried in turn, smallest first."""
    if not all(m is not None and m.resolved for m in pair):
        return None
    if math.isclose(*map(_strain_judged, pair), rel_tol=0.01):
        return pair
    spans = {sp["rate_1_per_s"] * sp[k] for sp in specs for k in ("window_s", "flow_s") if k in sp}
    for strain in sorted(spans):
        again = tuple(eta_over_strain(lg, sp, strain, G_ref, d_tolerance, G_upper) for lg, sp in zip(logs, specs))
        if all(m.resolved for m in again):
            return again
    return None


def _eta_of_table(
    t: dict,
    spec: dict,
    window_s: float,
    G_ref: float,
    d_tolerance: float,
    steady: float,
    elastic: float,
    G_upper: float = float("nan"),
) -> Measurement:
    time = t["v_simt"]
    sig = t["v_sigy"] - t["v_sigx"]
    eps = t["v_epsy"] - t["v_epsx"]
    n = len(time)
    info = {
        "method": "rate-controlled loading",
        "rate_imposed_1_per_s": spec["rate_1_per_s"],
        "window_s": window_s,
        **_damage(t),
        "G_ref_Pa": G_ref,
    }
    bad = _eta_precheck(float(time[-1] - time[0]), n, window_s, d_tolerance, info)
    if bad is not None:
        return bad
    half = slice(n // 2, n)
    th = time[half] - time[half][0]
    rate, u_rate = _rate_fit(th, eps[half])
    s_slope, s0, _ = _line(th, sig[half])
    mean = float(sig[half].mean())
    end = s0 + s_slope * float(th[-1])
    change = s_slope * float(th[-1])
    M = s_slope / rate if rate else float("nan")
    info.update(
        strain_rate_1_per_s=rate,
        strain_rate_uncertainty=u_rate,
        stress_Pa=mean,
        sigma_x_Pa=float(t["v_sigx"][half].mean()),
        stress_end_Pa=end,
        stress_change_Pa=change,
        loading_modulus_Pa=M,
    )
    if not mean > 0:
        return unresolved(f"the stress sigma_y - sigma_x = {mean:.3g} Pa is not compressive", **info)
    if not (rate > 0 and rate > 3.0 * u_rate):
        return unresolved(f"the ice did not strain measurably ({rate:.3g} +- {u_rate:.2g} 1/s)", **info)
    ratio = rate / spec["rate_1_per_s"]
    if not 0.2 <= ratio <= 5.0:
        return unresolved(
            f"the ice strained at {rate:.3g} 1/s, {ratio:.3g} x the imposed rate: it moves on its "
            "own (e.g. rubble spreading under gravity past its confinement), not under the "
            "loading",
            **info,
        )
    return _eta_verdict(sig[half], th, rate, u_rate, s0, s_slope, window_s, (G_ref, G_upper), steady, elastic, info)


def _eta_precheck(span: float, n: int, window_s: float, d_tolerance: float, info: dict) -> Measurement | None:
    """Why a rate probe's log cannot give eta (d changed, the window cut short,
    too few rows), or None."""
    if info["d_change"] > d_tolerance:
        return unresolved(
            f"d fell by {info['d_change']:.4f} during the probe (tolerance "
            f"{d_tolerance:g}): the ice broke on, it was not measured at one damage",
            **info,
        )
    if span < 0.95 * window_s:
        return unresolved(
            f"the probe stopped after {span:.3g} s of its {window_s:.3g} s window (the strain ran away to its stop)",
            **info,
        )
    if n < 20:
        return unresolved(f"{n} thermo rows (need 20)", **info)
    return None


def _eta_verdict(
    sig: np.ndarray,
    th: np.ndarray,
    rate: float,
    u_rate: float,
    s0: float,
    s_slope: float,
    window_s: float,
    stiffness: tuple[float, float],
    steady: float,
    elastic: float,
    info: dict,
) -> Measurement:
    """Flow (eta resolved), a solid (a lower bound) or a transient
    (unresolved), from the second half's stress ``sig`` against time ``th``;
    ``stiffness``: (G_ref, G_upper), see :func:`measure_eta_rate`."""
    G_ref, G_upper = stiffness
    mean = info["stress_Pa"]
    change = info["stress_change_Pa"]
    M = info["loading_modulus_Pa"]
    end = info["stress_end_Pa"]
    stiff = math.isfinite(G_ref) and G_ref > 0
    # flow: the stress no longer follows the strain (against the stiffness), or,
    # in a body with no elastic stiffness at all, the stress is steady
    flows = (M <= steady * G_ref and abs(change) <= 0.5 * mean) if stiff else abs(change) <= steady * mean
    if flows:
        resid = sig - (s0 + s_slope * th)
        s_unc = float(np.std(resid)) / math.sqrt(resid.size) * _ar1_factor(resid)
        eta = mean / rate
        rel = math.sqrt((u_rate / rate) ** 2 + (s_unc / mean) ** 2 + (0.5 * change / mean) ** 2)
        return Measurement(
            eta,
            RESOLVED,
            eta * rel,
            f"flow: the stress changed {change / mean:+.1%} over "
            f"{th[-1]:.3g} s at {rate:.3g} 1/s (d sigma/d eps = {M:.3g} Pa, G_ref {G_ref:.3g} Pa)",
            info,
        )
    if not stiff:
        return unresolved(
            f"the stress changed {change / mean:+.0%} over {th[-1]:.3g} s in a body with no "
            f"measured stiffness (G_ref {G_ref:.3g} Pa)",
            **info,
        )
    if M >= elastic * G_ref and M > VOIGT_SLACK * G_upper:
        return unresolved(
            f"the stress rose at {M:.3g} Pa per unit strain, {M / G_upper:.2g} x G_affine = {G_upper:.3g} Pa "
            "(the Voigt bound with x held): faster than any elastic loading of this body, a transient "
            "(e.g. an avalanche's ringing), not a solid",
            **info,
        )
    if M >= elastic * G_ref:
        return Measurement(
            end / rate,
            LOWER_BOUND,
            float("nan"),
            f"a solid: the stress rose elastically ({M:.3g} Pa per unit strain, G_ref "
            f"{G_ref:.3g} Pa) through the {window_s:.3g} s window; eta >= stress / strain "
            "rate at its end",
            info,
        )
    return unresolved(
        f"a transient: the stress follows the strain with {M / G_ref:.0%} of G_ref ({M:.3g} Pa), "
        f"neither flow (<= {steady:.0%}) nor elastic loading (>= {elastic:.0%})",
        **info,
    )


def measure_eta_creep(log_path, spec: dict, d_tolerance: float = 0.01, k_sigma: float = 3.0) -> Measurement:
    """eta (Pa s) of a creep log (the checkpoint's stress held): over the
    second half, mean stress over the strain rate fitted through the ringing.
    Resolved when the rate is above ``k_sigma`` uncertainties and d held; a
    lower bound ``stress / (k_sigma uncertainty)`` when the ice did not creep
    measurably; unresolved when the strain ran away to its stop (the ratio is
    then the boundary's inertia) or d changed."""
    t = probe_table(log_path)
    time, n = t["v_simt"], len(t["v_simt"])
    sig = t["v_sigy"] - t["v_sigx"]
    eps = t["v_epsy"] - t["v_epsx"]
    info = {"method": "creep (held stress)", "window_s": spec["window_s"], **_damage(t)}
    span = float(time[-1] - time[0])
    if span < 0.95 * spec["window_s"]:
        return unresolved(
            f"the strain ran away to its stop within {span:.3g} s under the held stress: the "
            "rate is the boundary's inertia, not a viscosity",
            **info,
        )
    if info["d_change"] > d_tolerance:
        return unresolved(f"d fell by {info['d_change']:.4f} during the creep (tolerance {d_tolerance:g})", **info)
    half = slice(n // 2, n)
    rate, unc = _rate_fit(time[half], eps[half])
    stress = float(sig[half].mean())
    info.update(strain_rate_1_per_s=rate, stress_Pa=stress)
    if not stress > 0:
        return unresolved(f"the held stress {stress:.3g} Pa is not compressive", **info)
    if rate > k_sigma * unc:
        return Measurement(stress / rate, RESOLVED, stress / rate * unc / rate, "creep resolved", info)
    return Measurement(
        stress / (k_sigma * unc),
        LOWER_BOUND,
        float("nan"),
        f"no measurable creep over {span:.3g} s (rate {rate:.2g} +- {unc:.2g} 1/s): a solid",
        info,
    )
