"""Packaging: the plugin loads into stock lmp through the entry point, builds
standalone with CMake against a LAMMPS source/header tree, and the deck
templates are filled strictly; the version, the deck templates and the
requirements each come from one place, and builds are portable unless asked."""

from __future__ import annotations

import os
import re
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
    out = subprocess.run(
        [str(Path(sys.executable).parent / "pyhidem"), "plugin"], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert Path(out) == Path(folder)


def test_plain_lmp_knows_the_styles(tmp_path):
    """No `plugin load` line: `plugin list` in a plain lmp shows both styles."""
    lmp = Path(sys.executable).parent / "lmp"
    (tmp_path / "in.list").write_text("plugin list\n")
    out = subprocess.run([str(lmp), "-in", "in.list"], capture_output=True, text=True, cwd=tmp_path).stdout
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
    subprocess.run(
        [
            cmake,
            "-S",
            str(ROOT / "lammps-plugin"),
            "-B",
            str(build),
            f"-DLAMMPS_SOURCE_DIR={headers}",
            "-DHIDEM_NATIVE=OFF",
            f"-DMPI_CXX_HEADER_DIR={Path(sys.prefix) / 'include'}",
        ],
        check=True,
        capture_output=True,
        env=env,
    )
    subprocess.run([cmake, "--build", str(build), "-j", "2"], check=True, capture_output=True, env=env)
    assert (build / "hidemplugin.so").exists()
    p = PullTest()
    (tmp_path / "in.pull").write_text(p.deck())
    env["HIDEM_PLUGIN_DIR"] = str(build)
    out = subprocess.run(
        [str(Path(sys.executable).parent / "lmp"), "-in", "in.pull"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=env,
        check=True,
    ).stdout
    assert f"Loaded 1 plugins from {build}" in out
    brk = read_break_log(tmp_path / p.log)
    assert len(brk) == 1 and p.eps_c < brk[0]["strain"] <= p.eps_c + p.strain_per_step * (1 + 1e-9)


def test_render_is_strict():
    values = dict(
        speed=0.01,
        strain_per_step=1e-6,
        eps_c=2e-4,
        box_xlo=-2,
        box_xhi=3,
        box_lo=-2,
        box_hi=2,
        d0=1.0,
        log="b.txt",
        E=1e9,
        nu=0.0,
        w=0.6,
        alpha=0.35,
        dt=1e-4,
        thermo=10,
        steps=100,
    )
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


# --------------------------------------------------------------- one source each
def _pyproject() -> dict:
    try:
        import tomllib
    except ImportError:  # Python < 3.11: the copy pip ships (as the Makefile does)
        from pip._vendor import tomli as tomllib
    with open(ROOT / "pyproject.toml", "rb") as f:
        return tomllib.load(f)


def _requirements(p: dict) -> list[str]:
    """What `make install` puts in first: build requirements, dependencies, test extra."""
    reqs = p["build-system"]["requires"] + p["project"]["dependencies"]
    return list(dict.fromkeys(reqs + p["project"]["optional-dependencies"]["test"]))


def test_the_version_is_written_once(monkeypatch):
    """pyproject.toml states no version: scikit-build-core's regex provider reads
    pyhidem/__init__.py's __version__, and the installed distribution carries it."""
    from importlib import metadata

    import pyhidem

    p = _pyproject()
    assert "version" not in p["project"] and "version" in p["project"]["dynamic"]
    conf = dict(p["tool"]["scikit-build"]["metadata"]["version"])
    assert conf.pop("provider") == "scikit_build_core.metadata.regex"
    assert conf["input"] == "pyhidem/__init__.py"
    regex = pytest.importorskip("scikit_build_core.metadata.regex")
    monkeypatch.chdir(ROOT)
    assert regex.dynamic_metadata("version", conf) == pyhidem.__version__
    assert metadata.version("pyhidem") == pyhidem.__version__, (
        "the installed pyhidem is another version than this tree's: make install"
    )
    # nor does the plugin's CMake project carry a copy
    cmake = (ROOT / "lammps-plugin" / "CMakeLists.txt").read_text()
    assert not re.search(r"^\s*project\([^)]*\bVERSION\b", cmake, re.M)


def _template_names_in_code() -> set[str]:
    """The deck templates pyhidem's code renders by name: render("<name>", ...) and
    the rubble scene's rubble.lammps / rubble.liggghts."""
    names = set()
    for src in (ROOT / "pyhidem").glob("*.py"):
        text = src.read_text()
        names |= {f"{n}.lammps" for n in re.findall(r'\brender\(\s*"(\w+)"', text)}
        if 'f"rubble.{ext}"' in text:
            names |= {"rubble.lammps", "rubble.liggghts"}
    return names


def test_deck_templates_come_from_one_lookup():
    """Every template the code names is found in deck.DECKS_DIR, which is the package
    data pyhidem/decks where that exists and else (a source checkout on PYTHONPATH)
    the checkout's decks/; the installed distribution carries every template of decks/
    as pyhidem/decks/."""
    from importlib import metadata
    from importlib.resources import files

    from pyhidem import deck

    names = _template_names_in_code()
    assert {"pull.lammps", "compression.lammps", "loading.lammps", "rubble.liggghts"} <= names
    packaged = Path(str(files("pyhidem") / "decks"))
    assert deck.DECKS_DIR == (packaged if packaged.is_dir() else packaged.parent.parent / "decks")
    missing = sorted(n for n in names if not (deck.DECKS_DIR / n).is_file())
    assert not missing, f"templates named in the code but not in {deck.DECKS_DIR}: {missing}"
    shipped = {str(f) for f in metadata.distribution("pyhidem").files or ()}
    in_tree = {f"pyhidem/decks/{f.name}" for f in (ROOT / "decks").iterdir() if f.is_file()}
    assert in_tree <= shipped, f"not installed (make install): {sorted(in_tree - shipped)}"


def test_the_installed_package_finds_its_own_decks(tmp_path):
    """The installed copy (no source tree on sys.path) reads its package data."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            "import pyhidem, pyhidem.deck as d; print(pyhidem.__file__); print(d.DECKS_DIR); "
            "print(' '.join(d.template_names()))",
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.splitlines()
    init, decks, names = Path(out[0]), Path(out[1]), set(out[2].split())
    assert init.parent != ROOT / "pyhidem", f"imported the source tree, not the installed copy: {init}"
    assert decks == init.parent / "decks"
    assert {n[: -len(".lammps")] for n in _template_names_in_code() if n.endswith(".lammps")} <= names


def test_the_makefile_takes_the_requirements_from_pyproject():
    """No requirement of pyproject.toml is typed out again in the Makefile (or mk/*.mk):
    `make print-requirements`, the list `make install` hands to pip, is pyproject's."""
    reqs = _requirements(_pyproject())
    assert "lammps[mpi]==2025.7.22.*" in reqs
    makefiles = [ROOT / "Makefile", *sorted((ROOT / "mk").glob("*.mk"))]
    text = "\n".join(f.read_text() for f in makefiles)
    for req in reqs:
        name = re.match(r"[A-Za-z0-9._-]+", req).group(0)
        pin = re.compile(rf"(?<![\w.-]){re.escape(name)}(\[[^\]]*\])?\s*(==|>=|<=|~=|!=|<|>)", re.I)
        assert not pin.search(text), f"{req} typed out in the Makefile: {pin.search(text).group(0)}"
    make = shutil.which("make")
    assert make
    out = subprocess.run(
        [make, "-s", "-C", str(ROOT), "print-requirements", f"PY={sys.executable}"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert out.splitlines() == reqs


def test_builds_are_portable_unless_asked():
    """-march=native only under HIDEM_NATIVE, which is off by default in CMake and for
    every wheel (pyproject passes OFF); `make install` turns it on for its .venv."""
    cmake = (ROOT / "lammps-plugin" / "CMakeLists.txt").read_text()
    # the code without comments and without the text of strings (messages, help)
    code = "\n".join(line.split("#", 1)[0] for line in cmake.splitlines())
    code = re.sub(r'"[^"]*"', '""', code)
    opt = re.search(r'^\s*option\(\s*HIDEM_NATIVE\s+""\s+(\w+)\s*\)', code, re.M)
    assert opt and opt.group(1).upper() in ("OFF", "FALSE", "NO", "0")
    block = re.search(r"^if\(HIDEM_NATIVE\)\n(.*?)^endif\(\)", code, re.M | re.S)
    assert block and "-march=native" in block.group(1)
    assert "-march=native" not in code.replace(block.group(0), "")
    assert _pyproject()["tool"]["scikit-build"]["cmake"]["define"]["HIDEM_NATIVE"] == "OFF"
    makefile = (ROOT / "Makefile").read_text()
    assert re.search(r"^HIDEM_NATIVE \?= ON$", makefile, re.M)
    assert "--config-settings=cmake.define.HIDEM_NATIVE=$(HIDEM_NATIVE)" in makefile
