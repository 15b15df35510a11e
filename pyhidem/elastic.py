"""Elastic constants of the intact beam lattice, from its geometry alone.

Every site of an FCC lattice is a centre of symmetry, so under a uniform strain
no site moves off the affine position or rotates: the constants are a sum over
the 6 bonds of one site (each shared by two sites) of ``f (x) r`` over the
volume one particle stands for, each bond a spring ``k_axial`` along it and
``k_transverse`` across it (a hidem/beam beam's ``E A / L0`` and
``12 E I / L0**3`` with its ends' rotations held).

The lattice is cubic, not isotropic: its Zener ratio ``2 C44 / (C11 - C12)``
is 1.31 for the beams of every preset (``w = 0.6 d0``, ``nu = 0``), so a
slab's moduli in its plane depend on how the lattice is turned
(:data:`pyhidem.lattice.ORIENTATIONS`): :func:`scene_constants` gives them in
the scene's axes, :func:`uniaxial` the Young's modulus and lateral ratios a
load along one axis measures.

Constants are 6x6 Voigt matrices (Pa) in the order xx, yy, zz, yz, xz, xy with
engineering shear strains.
"""

from __future__ import annotations

import math

import numpy as np

from .bpm import beam_section
from .lattice import particle_volume

__all__ = [
    "FCC_NEIGHBOURS",
    "beam_springs",
    "lattice_constants",
    "rotate_about_z",
    "scene_constants",
    "uniaxial",
    "zener_ratio",
]

#: unit vectors to the 12 nearest neighbours of an FCC site, cube axes along x, y, z
FCC_NEIGHBOURS = np.array(
    [(a, b, 0) for a in (1, -1) for b in (1, -1)]
    + [(a, 0, b) for a in (1, -1) for b in (1, -1)]
    + [(0, a, b) for a in (1, -1) for b in (1, -1)],
    dtype=float,
) / math.sqrt(2.0)

_VOIGT = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))

#: the angle about z (rad) by which each lattice orientation turns the cube axes
_TURN = {"cube": 0.0, "diagonal": math.pi / 4.0}


def beam_springs(E: float, nu: float, w: float, d0: float) -> tuple[float, float]:
    """(axial, transverse) stiffness (N/m) of one beam of length ``d0`` and
    square side ``w``: ``E A / d0`` and ``12 E I / d0**3``."""
    sec = beam_section(E, nu, w)
    return E * sec["A"] / d0, 12.0 * E * sec["I"] / d0**3


def lattice_constants(k_axial: float, k_transverse: float, d0: float) -> np.ndarray:
    """Voigt 6x6 constants (Pa; Pa s for dashpots) of an FCC lattice of bonds of
    length ``d0``, cube axes along x, y, z, under a uniform strain."""
    if d0 <= 0.0:
        raise ValueError(f"d0 must be > 0, got {d0}")
    C = np.zeros((6, 6))
    for j, (a, b) in enumerate(_VOIGT):
        eps = np.zeros((3, 3))
        eps[a, b] = eps[b, a] = 1.0 if a == b else 0.5
        r = d0 * FCC_NEIGHBOURS
        u = r @ eps
        un = (u * FCC_NEIGHBOURS).sum(axis=1)[:, None] * FCC_NEIGHBOURS
        f = k_axial * un + k_transverse * (u - un)
        sig = 0.5 * np.einsum("ni,nj->ij", f, r) / particle_volume(d0)
        C[:, j] = [sig[p, q] for p, q in _VOIGT]
    return C


def _tensor(C: np.ndarray) -> np.ndarray:
    T = np.zeros((3, 3, 3, 3))
    for p, (i, j) in enumerate(_VOIGT):
        for q, (k, l) in enumerate(_VOIGT):
            for a, b in ((i, j), (j, i)):
                for c, d in ((k, l), (l, k)):
                    T[a, b, c, d] = C[p, q]
    return T


def rotate_about_z(C: np.ndarray, angle: float) -> np.ndarray:
    """The constants ``C`` of a material turned by ``angle`` (rad) about z,
    in the fixed axes."""
    c, s = math.cos(angle), math.sin(angle)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    T = np.einsum("ia,jb,kc,ld,abcd->ijkl", R, R, R, R, _tensor(np.asarray(C, dtype=float)))
    return np.array([[T[i, j, k, l] for k, l in _VOIGT] for i, j in _VOIGT])


def scene_constants(scene) -> np.ndarray:
    """The intact lattice's constants (Pa) in a scene's axes: its beams
    (``E``, ``nu``, ``w``, ``d0``) on its lattice, turned as its
    ``lattice_orientation`` says. The infinite, unbroken lattice: a body's
    surfaces and porosity lower them (a bond sum over its own data file
    gives those)."""
    C = lattice_constants(*beam_springs(scene.E, scene.nu, scene.w, scene.d0), scene.d0)
    return rotate_about_z(C, _TURN[scene.lattice_orientation])


def uniaxial(C: np.ndarray, axis: int = 1) -> tuple[float, np.ndarray]:
    """Young's modulus (Pa) along ``axis`` (0, 1, 2 for x, y, z) and the
    lateral ratios ``-eps_k / eps_axis`` (k = x, y, z; 1 at ``axis`` itself
    returned as -1) under a stress along ``axis`` alone."""
    S = np.linalg.inv(np.asarray(C, dtype=float))
    return 1.0 / S[axis, axis], -S[:3, axis] / S[axis, axis]


def zener_ratio(C: np.ndarray) -> float:
    """``2 C44 / (C11 - C12)`` of cubic constants in their cube axes: 1 for an
    isotropic material."""
    return 2.0 * C[3, 3] / (C[0, 0] - C[0, 1])
