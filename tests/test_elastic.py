"""The intact lattice's elastic constants (pyhidem.elastic) against textbook
results: central-spring FCC, the rotation of cubic constants, isotropy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pyhidem.elastic import lattice_constants, rotate_about_z, scene_constants, uniaxial, zener_ratio
from pyhidem.scene import preset


def test_lattice_constants_of_central_springs():
    """The bond sum reproduces the textbook FCC result for central springs:
    C11 = 2k/a, C12 = C44 = k/a with a = sqrt(2) d0 the cube edge (Zener 2)."""
    k, d0 = 3.0e8, 2.0
    C = lattice_constants(k, 0.0, d0)
    a = np.sqrt(2.0) * d0
    assert C[0, 0] == pytest.approx(2 * k / a, rel=1e-12)
    assert C[0, 1] == pytest.approx(k / a, rel=1e-12)
    assert C[3, 3] == pytest.approx(k / a, rel=1e-12)
    assert zener_ratio(C) == pytest.approx(2.0, rel=1e-12)


def test_a_quarter_turn_leaves_cubic_constants_and_an_isotropic_material_any_turn():
    C = lattice_constants(3.0e8, 1.0e8, 1.5)
    np.testing.assert_allclose(rotate_about_z(C, math.pi / 2), C, atol=1e-9 * C.max())
    lam, mu = 2.0e9, 1.0e9
    iso = np.zeros((6, 6))
    iso[:3, :3] = lam
    iso[np.arange(3), np.arange(3)] = lam + 2 * mu
    iso[np.arange(3, 6), np.arange(3, 6)] = mu
    np.testing.assert_allclose(rotate_about_z(iso, 0.3), iso, atol=1e-9 * iso.max())
    assert zener_ratio(iso) == pytest.approx(1.0)
    E, lateral = uniaxial(iso)
    assert E == pytest.approx(mu * (3 * lam + 2 * mu) / (lam + mu))
    assert lateral[0] == pytest.approx(lam / (2 * (lam + mu)))


def test_the_turned_lattice_has_the_cubic_modulus_along_110():
    """Turned 45 degrees about z, the modulus along y is the cubic crystal's
    along [110], 1/E = (S11 + S12)/2 + S44/4 in the cube axes' compliances,
    and its lateral ratio along [-110] is -(S11 + S12 - S44/2) / (S11 + S12 + S44/2)."""
    scene = preset("sea-ice", "demo")
    C = scene_constants(scene)
    S = np.linalg.inv(C)
    E110 = 1.0 / ((S[0, 0] + S[0, 1]) / 2 + S[3, 3] / 4)
    nu110 = -(S[0, 0] + S[0, 1] - S[3, 3] / 2) / (S[0, 0] + S[0, 1] + S[3, 3] / 2)
    E, lateral = uniaxial(scene_constants(scene.replace(lattice_orientation="diagonal")))
    assert E == pytest.approx(E110, rel=1e-12)
    assert lateral[0] == pytest.approx(nu110, rel=1e-12)
    assert lateral[2] == pytest.approx(-S[0, 2] * E110, rel=1e-12)
    # the beams make the lattice cubic, not isotropic: stiffer along [110]
    assert zener_ratio(C) == pytest.approx(1.3077, abs=1e-4)
    assert E / uniaxial(C)[0] == pytest.approx(1.163, abs=1e-3)
