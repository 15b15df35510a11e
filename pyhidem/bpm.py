"""Coefficients of upstream LAMMPS BPM bond styles equivalent to ``hidem/beam``.

``bond_style hidem/beam`` (this plugin) and ``bond_style bpm/rotational``
(LAMMPS BPM package) both join two ``bpm/sphere`` particles with axial, shear,
bending and twisting stiffness.  The functions here translate the beam's
material parameters (E, nu, w, eps_c, alpha, damping) into the
``bpm/rotational`` (and, axially only, ``bpm/spring``) coefficients that give
the same small-deformation response.  See ``lammps-plugin/doc/bpm_mapping.rst``
for the derivation, the measured agreement and the places where the two models
differ; ``tests/test_bpm_mapping.py`` checks every statement made here.
"""

from __future__ import annotations

import math

__all__ = [
    "beam_section",
    "rotational_coefficients",
    "bpm_bond_coeff",
    "scene_bond_coeff",
    "bpm_deck",
    "BOND_MODELS",
    "spring_coefficients",
    "spring_bond_coeff",
    "NO_BREAK",
]

#: threshold used for a criterion term that hidem/beam does not have (or that is
#: switched off): large enough that its share of the B-sum is below 1e-290
NO_BREAK = 1.0e300

_ROT_ORDER = ("Kr", "Ks", "Kt", "Kb", "Fcr", "Fcs", "Tct", "Tcb", "gnorm", "gslide", "groll", "gtwist")


def beam_section(E, nu, w, torsion="hidem"):
    """Section properties of the hidem/beam square beam.

    Returns ``dict(A, I, J, G)`` with ``A = w^2``, ``I = w^4/12``,
    ``J = w^4/6`` (*torsion hidem*) or ``0.1406 w^4`` (*torsion saint-venant*)
    and ``G = E / (2 (1 + nu))``.
    """
    if E <= 0 or w <= 0:
        raise ValueError("E and w must be > 0")
    if not -1.0 < nu < 0.5:
        raise ValueError("nu must be in (-1, 0.5)")
    if torsion == "hidem":
        J = w**4 / 6.0
    elif torsion == "saint-venant":
        J = 0.1406 * w**4
    else:
        raise ValueError(f"torsion must be 'hidem' or 'saint-venant', not {torsion!r}")
    return dict(A=w * w, I=w**4 / 12.0, J=J, G=E / (2.0 * (1.0 + nu)))


def rotational_coefficients(
    E, nu, w, L0, eps_c, alpha, damp=(0.0, 0.0, 0.0, 0.0), torsion="hidem", normalize=False, breakable=True
):
    """``bond_style bpm/rotational`` coefficients equivalent to a hidem/beam bond.

    Parameters
    ----------
    E, nu, w : float
        Young's modulus, Poisson ratio and section side of the hidem/beam bond
        (its ``bond_coeff`` values).
    L0 : float
        Rest length of the bond (distance between the particle centres when it
        forms).  bpm/rotational's ``Kr``, ``Ks`` are per bond type, so the
        mapping is exact for bonds of this length (a regular lattice).
    eps_c, alpha : float
        hidem/beam's critical strain and rotation coefficient.
    damp : 4 floats
        hidem/beam's ``damp gamma_n gamma_s gamma_r gamma_t``.
    torsion : {'hidem', 'saint-venant'}
        hidem/beam's *torsion* keyword (J = w^4/6 or 0.1406 w^4).
    normalize : bool
        Give the coefficients for ``bond_style bpm/rotational normalize yes``,
        under which LAMMPS divides ``Kr`` and ``Ks`` by the rest length.
    breakable : bool
        False gives thresholds that never break (:data:`NO_BREAK`), as
        hidem/beam's ``break no``.

    Returns
    -------
    dict
        ``Kr, Ks, Kt, Kb, Fcr, Fcs, Tct, Tcb, gnorm, gslide, groll, gtwist``
        (the 12 ``bond_coeff`` values of bpm/rotational, in its order) and,
        for information, ``L0``, ``theta_c`` (critical relative rotation,
        rad) and ``normalize``.

    Notes
    -----
    Stiffness, term by term (A, I, J, G from :func:`beam_section`):

    * ``Kr = EA/L0`` -- bpm/rotational's normal force ``Kr (r - r0)`` is the
      beam's axial force exactly, at any stretch or compression.
    * ``Kt = GJ/L0`` -- twist torque ``Kt psi`` vs the beam's
      ``GJ/L0 sin psi cos psi`` (energy ``GJ/(2L0) sin^2 psi``): equal to
      first order, ratio ``2 psi / sin 2 psi`` (``1 + 2 psi^2/3``).
    * ``Ks = 12 EI/L0^3`` and ``Kb = EI/L0`` -- together these reproduce the
      whole bending/shear block of the 12x12 Euler--Bernoulli matrix, not just
      particular modes.  bpm/rotational's shear force is ``Ks`` times the
      transverse offset of the bond vector measured from the *mean* rotation
      of the two ends (its displacement term uses particle 2's frame and its
      relative-rotation term adds half the relative rotation), i.e.
      ``V = Ks (dv - L0 (theta_1 + theta_2)/2)``, the beam's
      ``12EI/L0^3 dv - 6EI/L0^2 (theta_1 + theta_2)``.  It applies the couple
      ``V L/2`` to each end, which gives the beam's ``6EI/L0^2`` coupling and
      ``3EI/L0`` of each of the ``4EI/L0`` and ``2EI/L0`` bending terms
      (``4 = 3 + 1``, ``2 = 3 - 1``).  The rest, ``+-EI/L0 (theta_1 -
      theta_2)``, is the bending torque ``Kb theta`` on the relative
      rotation.  Choosing ``Kb`` from the end stiffness alone (``4EI/L0``,
      as one might read the beam's diagonal) would double-count the shear
      couple: a pure relative bending ``theta_1 = -theta_2`` would then be
      four times too stiff.
    * Beyond first order the two differ: bpm/rotational uses angles where
      the beam uses sines, measures shear in particle 2's frame (its
      finite-deformation stiffness is not symmetric, it has no energy), and
      takes its reference bond direction in the *space* frame, so it is only
      stress-free at formation if the particle orientations are the identity
      then (true after ``create_atoms``/``read_data``); hidem/beam stores the
      reference in the body frames and accepts any orientation.

    Fracture: hidem/beam breaks when ``(L - L0) + alpha |dtheta| > eps_c L0``
    (``tension signed``, the default; ``max(L - L0, 0)`` with ``tension
    positive``).  bpm/rotational breaks when ``B = Fr/Fcr + |Fs|/Fcs +
    |Tb|/Tcb + |Tt|/Tct >= 1`` (B clipped at 0).  With ``Fcr = EA eps_c``
    (``Fr/Fcr = (L - L0)/(eps_c L0)``), ``Tcb = Kb theta_c``, ``Tct = Kt
    theta_c``, ``theta_c = eps_c L0 / alpha`` and ``Fcs`` = :data:`NO_BREAK`
    (the beam has no shear-force criterion) the two agree for pure tension,
    pure bending, pure twist and for tension or compression plus either of
    them (compression lowers both: bpm's ``Fr < 0``, the beam's signed
    ``L - L0``; with ``tension positive`` only bpm's); they differ (b) for combined bending and twist, where bpm sums
    the two angles (l1 norm) and the beam takes the rotation angle (about
    the l2 norm; *rotation maxcomp* the largest component), so bpm breaks
    up to sqrt(2) earlier; (c) in the force just before the break: unless
    ``bond_style bpm/rotational smooth no``, bpm multiplies all its forces
    by ``1 - B^4``.  ``alpha = 0`` gives ``Tcb = Tct`` = :data:`NO_BREAK`.

    Damping: ``gnorm = gamma_n``, ``gslide = gamma_s`` (same objective
    velocities), ``gtwist = 2 gamma_t`` and ``groll = 2 gamma_r / L0``
    (bpm applies ``gtwist/2`` and ``groll L/2`` per unit relative angular
    velocity; the rolling term uses the current length L, so it matches to
    first order in the strain).
    """
    if L0 <= 0:
        raise ValueError("L0 must be > 0")
    if eps_c <= 0 or alpha < 0:
        raise ValueError("eps_c must be > 0 and alpha >= 0")
    s = beam_section(E, nu, w, torsion)
    A, I, J, G = s["A"], s["I"], s["J"], s["G"]
    Kr = E * A / L0
    Ks = 12.0 * E * I / L0**3
    Kt = G * J / L0
    Kb = E * I / L0
    theta_c = eps_c * L0 / alpha if alpha > 0 else math.inf
    if breakable:
        Fcr = E * A * eps_c
        Tcb = Kb * theta_c if alpha > 0 else NO_BREAK
        Tct = Kt * theta_c if alpha > 0 else NO_BREAK
    else:
        Fcr = Tcb = Tct = NO_BREAK
    gn, gs, gr, gt = (float(g) for g in damp)
    out = dict(
        Kr=Kr * (L0 if normalize else 1.0),
        Ks=Ks * (L0 if normalize else 1.0),
        Kt=Kt,
        Kb=Kb,
        Fcr=Fcr,
        Fcs=NO_BREAK,
        Tct=Tct,
        Tcb=Tcb,
        gnorm=gn,
        gslide=gs,
        groll=2.0 * gr / L0,
        gtwist=2.0 * gt,
    )
    out.update(L0=L0, theta_c=theta_c, normalize=bool(normalize))
    return out


def bpm_bond_coeff(bond_type, coeffs=None, **kwargs) -> str:
    """The ``bond_coeff`` line of bpm/rotational.

    ``coeffs`` is a dict from :func:`rotational_coefficients`; without it the
    keyword arguments are passed to that function.  Example::

        bpm_bond_coeff(1, E=1e9, nu=0.3, w=0.6, L0=1.0, eps_c=2e-4, alpha=0.35)
    """
    c = rotational_coefficients(**kwargs) if coeffs is None else coeffs
    return f"bond_coeff {bond_type} " + " ".join(f"{float(c[k])!r}" for k in _ROT_ORDER)


def spring_coefficients(E, nu, w, L0, eps_c, damp=0.0, normalize=False):
    """``bond_style bpm/spring`` coefficients (axial only).

    bpm/spring's bond force is ``k (r - r0)`` with ``k = EA/L0`` (``EA`` under
    ``normalize yes``); it breaks at the strain ``ecrit = eps_c`` (the beam's
    pure-tension break; it has no rotation term) and damps the normal relative
    velocity with ``gamma = gamma_n``.  It carries no shear, bending or
    twist: only the beam's axial row of the 12x12 matrix is reproduced, and a
    lattice of such springs has no resistance to bond rotation (an FCC
    network is still rigid, with a smaller shear modulus).

    Returns ``dict(k, ecrit, gamma)``.
    """
    s = beam_section(E, nu, w)
    k = E * s["A"] / L0
    return dict(k=k * (L0 if normalize else 1.0), ecrit=float(eps_c), gamma=float(damp))


def spring_bond_coeff(bond_type, coeffs=None, **kwargs) -> str:
    """The ``bond_coeff`` line of bpm/spring (``k ecrit gamma``)."""
    c = spring_coefficients(**kwargs) if coeffs is None else coeffs
    return f"bond_coeff {bond_type} {c['k']!r} {c['ecrit']!r} {c['gamma']!r}"


#: bond models a pyhidem deck can be rewritten for (:func:`bpm_deck`)
BOND_MODELS = ("hidem", "bpm/rotational", "bpm/spring")


def scene_bond_coeff(scene, style, breakable=True) -> str:
    """The ``bond_coeff 1 ...`` values (after the type) of ``style`` for the
    beams of a :class:`pyhidem.scene.Scene` (rest length ``scene.d0``)."""
    damp = scene.beam_damping_coefficients() if scene.beam_damping > 0 else (0.0, 0.0, 0.0, 0.0)
    if style == "bpm/rotational":
        c = rotational_coefficients(
            scene.E, scene.nu, scene.w, scene.d0, scene.eps_c, scene.alpha, damp=damp, breakable=breakable
        )
        return " ".join(f"{float(c[k])!r}" for k in _ROT_ORDER)
    if style == "bpm/spring":
        c = spring_coefficients(
            scene.E, scene.nu, scene.w, scene.d0, scene.eps_c if breakable else NO_BREAK, damp=damp[0]
        )
        return f"{c['k']!r} {c['ecrit']!r} {c['gamma']!r}"
    raise ValueError(f"style must be 'bpm/rotational' or 'bpm/spring', not {style!r}")


def bpm_deck(text: str, scene, style: str, n_bonds: int) -> str:
    """A deck written by :func:`pyhidem.deck.write_scene` (compression run or
    probe), rewritten for the upstream bond ``style`` (``bpm/rotational`` or
    ``bpm/spring``) with the mapped coefficients; everything else (contacts,
    loading, buoyancy, time step, checkpoints) stays as written.

    * ``bond_style hidem/beam ...`` becomes ``bond_style STYLE smooth no
      overlay/pair yes`` (contacts act between bonded particles too, as with
      hidem/beam under ``special_bonds lj 1 1 1``; no break log), after
      ``read_data`` (BPM styles need the box), and ``special_bonds`` becomes
      ``lj 1 1 1 coul 1 1 1`` (overlay/pair yes needs those weights; the
      hidem/beam decks' ``lj 0 1 1`` only skips the contacts of intact beams,
      whose particles never touch: the same run, tests/test_beam_contacts.py);
    * ``bond_coeff 1|* ... break no`` (settling) gets thresholds that never
      break, the other ``bond_coeff 1`` lines the mapped thresholds (a deck
      with several bond types, strength classes, is refused);
    * hidem/beam's counters ``f_hidem_beam[1]`` (breaks), ``[5]`` (intact
      beams) and ``[6]`` (beams at the start) become variables from
      ``compute nbond/atom`` (``n_bonds``: the beams in the data file);
    * a ``run 0 post no`` before the checkpoint loop makes that compute current
      for the first damage test.
    """
    if style not in ("bpm/rotational", "bpm/spring"):
        raise ValueError(f"style must be 'bpm/rotational' or 'bpm/spring', not {style!r}")
    counters = (
        "compute         bpm_nb all nbond/atom\n"
        "compute         bpm_nbs all reduce sum c_bpm_nb\n"
        "variable        bpm_intact equal c_bpm_nbs/2\n"
        f"variable        bpm_total equal {int(n_bonds)}\n"
        "variable        bpm_breaks equal v_bpm_total-v_bpm_intact"
    )
    out, defined, box, held = [], False, False, None
    for line in text.splitlines():
        words = line.split()
        if words[:1] in (["read_data"], ["read_restart"]):
            box = True
            if held:  # BPM styles need the box: after read_data
                line += "\n" + held
                held = None
        if words[:1] == ["special_bonds"]:
            line = "special_bonds   lj 1 1 1 coul 1 1 1"
        elif words[:2] == ["bond_style", "hidem/beam"]:
            line = f"bond_style      {style} smooth no overlay/pair yes"
            if not box:
                held = line
                continue
        elif words[:1] == ["bond_coeff"] and words[1:2] not in (["1"], ["*"]):
            raise ValueError(
                f"bpm_deck maps one bond type; this deck has several ({line.strip()!r}: "
                "a scene with strength classes, Scene.strength_weibull)"
            )
        elif words[:2] in (["bond_coeff", "1"], ["bond_coeff", "*"]):
            breakable = "break" not in words or words[words.index("break") + 1] != "no"
            line = f"bond_coeff      1 {scene_bond_coeff(scene, style, breakable)}"
            if not defined:
                line += "\n" + counters
                defined = True
        elif words[:3] == ["variable", "level", "index"]:
            line = "run             0 post no\n" + line
        line = (
            line.replace("f_hidem_beam[1]", "v_bpm_breaks")
            .replace("f_hidem_beam[5]", "v_bpm_intact")
            .replace("f_hidem_beam[6]", "v_bpm_total")
        )
        out.append(line)
    if "hidem" in "\n".join(l for l in out if not l.lstrip().startswith("#")):
        raise ValueError("the deck still uses hidem/beam after the rewrite")
    return "\n".join(out) + "\n"
