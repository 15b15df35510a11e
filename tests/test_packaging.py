"""Packaging: the plugin loads into stock lmp through the entry point, builds
standalone with CMake against a LAMMPS source/header tree, and the deck
templates are filled strictly."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pyhidem.deck import render
from pyhidem.dumps import read_break_log
from pyhidem.validation import PullTest

ROOT = Path(__file__).resolve().parents[1]


def test_entry_point_gives_the_plugin_folder():
    from importlib import metadata
    eps = [ep for ep in metadata.entry_points(group="lammps.plugins") if ep.name == "hidem"]
    assert eps, "pyhidem registers no lammps.plugins entry point"
    folder = eps[0].load()()
    assert (Path(folder) / "hidemplugin.so").exists()
    out = subprocess.run([str(Path(sys.executable).parent / "pyhidem"), "plugin"],
                         capture_output=True, text=True, check=True).stdout.strip()
    assert Path(out) == Path(folder)


def test_plain_lmp_knows_the_styles(tmp_path):
    """No `plugin load` line: `plugin list` in a plain lmp shows both styles."""
    lmp = Path(sys.executable).parent / "lmp"
    (tmp_path / "in.list").write_text("plugin list\n")
    out = subprocess.run([str(lmp), "-in", "in.list"], capture_output=True, text=True,
                         cwd=tmp_path).stdout
    assert "bond style plugin hidem/beam" in out and "fix style plugin buoyancy" in out


@pytest.mark.slow
def test_standalone_cmake_build_against_a_header_tree(tmp_path):
    """The same CMake project builds with -D LAMMPS_SOURCE_DIR (here the wheel's
    header folder stands in for a LAMMPS src/ tree) and the result, handed to lmp
    through HIDEM_PLUGIN_DIR, breaks a pulled bond at eps_c."""
    import lammps
    headers = Path(lammps.__file__).parent / "include" / "lammps"
    build = tmp_path / "build"
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}")
    cmake = shutil.which("cmake")
    assert cmake
    subprocess.run([cmake, "-S", str(ROOT / "lammps-plugin"), "-B", str(build),
                    f"-DLAMMPS_SOURCE_DIR={headers}", "-DHIDEM_NATIVE=OFF",
                    f"-DMPI_CXX_HEADER_DIR={Path(sys.prefix) / 'include'}"],
                   check=True, capture_output=True, env=env)
    subprocess.run([cmake, "--build", str(build), "-j", "2"], check=True, capture_output=True, env=env)
    assert (build / "hidemplugin.so").exists()
    p = PullTest()
    (tmp_path / "in.pull").write_text(p.deck())
    env["HIDEM_PLUGIN_DIR"] = str(build)
    out = subprocess.run([str(Path(sys.executable).parent / "lmp"), "-in", "in.pull"], cwd=tmp_path,
                         capture_output=True, text=True, env=env, check=True).stdout
    assert f"Loaded 1 plugins from {build}" in out
    brk = read_break_log(tmp_path / p.log)
    assert len(brk) == 1 and p.eps_c < brk[0]["strain"] <= p.eps_c + p.strain_per_step * (1 + 1e-9)


def test_render_is_strict():
    values = dict(speed=0.01, strain_per_step=1e-6, eps_c=2e-4, box_xlo=-2, box_xhi=3, box_lo=-2,
                  box_hi=2, d0=1.0, log="b.txt", E=1e9, nu=0.0, w=0.6, alpha=0.35, dt=1e-4,
                  thermo=10, steps=100)
    text = render("pull", **values)
    assert "@" not in text and "bond_coeff      1 1000000000.0 0.0 0.6 0.0002 0.35" in text
    with pytest.raises(KeyError, match="needs values for \\['dt'\\]"):
        render("pull", **{k: v for k, v in values.items() if k != "dt"})
    with pytest.raises(KeyError, match="no placeholder for \\['colour'\\]"):
        render("pull", colour="red", **values)
    with pytest.raises(FileNotFoundError, match="no deck template"):
        render("nonesuch")


def test_package_names_are_unambiguous():
    """Every name in pyhidem.__all__ resolves; pyhidem.figures is the figures
    module (Figure 3, Figure 4, the maps), the figures of a run folder are
    pyhidem.rheology.figures."""
    import types

    import pyhidem
    for name in pyhidem.__all__:
        assert getattr(pyhidem, name) is not None, name
    assert isinstance(pyhidem.figures, types.ModuleType)
    assert callable(pyhidem.figures.figure4) and callable(pyhidem.figures.figure3)
    from pyhidem.rheology import figures
    assert callable(figures) and not isinstance(figures, types.ModuleType)
