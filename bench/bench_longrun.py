"""Long run: 1e6 steps of the sea-ice ``tiny`` preset floating at rest (no
loading), the drift of its mean floating level.

The deck is the one pyhidem writes for the scene up to the loading block:
data file, groups, beams with damping, gravity + ``fix buoyancy`` (water
drag), settling with fracture off; then fracture on and ``--steps`` more
steps. Contacts are left out (``Scene.contacts = False``: an intact floating
slab has none). Thermo every ``steps/200``: the mean height of the particles
(xcm z, m), kinetic energy, intact beams, atoms.

Before the measured run the slab's heave (the start's small offset from
equilibrium) is damped critically for 5/omega (``fix viscous``), then
removed. Drift = mean level over the last tenth of the measured run minus the
first tenth. Tolerance: |drift| <= 1 mm (5e-4 d0), no atom lost, no
beam broken, everything finite. Writes bench/out/longrun.md.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchutil import cpu_model, write_report  # noqa: E402

from pyhidem.deck import write_scene  # noqa: E402
from pyhidem.dumps import parse_thermo  # noqa: E402
from pyhidem.launch import run_deck  # noqa: E402
from pyhidem.scene import preset  # noqa: E402

TOL_M = 1e-3  # drift of the mean floating level, m


def floating_deck(folder: Path, steps: int, **overrides) -> tuple[str, object]:
    """The tiny preset's deck up to its loading block, then ``steps`` steps with
    fracture on; returns (deck text, DeckInfo). ``folder`` gets the data file."""
    import math

    scene = preset("sea-ice", "tiny", contacts=False, **overrides)
    info = write_scene(scene, folder)
    text = info.deck.read_text()
    head = text[: text.index("# --- loading")]
    every = max(1, steps // 200)
    # heave of the slab: stiffness rho_w g per unit area against rho_i H; critical
    # viscous damping for 8/omega removes the start's offset (to e^-8)
    omega = math.sqrt(scene.rho_w * scene.g / (scene.rho_i * scene.thickness))
    gamma = 2.0 * scene.particle_mass * omega
    damp_steps = int(math.ceil(8.0 / omega / info.dt))
    deck = (
        head
        + f"""# --- the settled state: heave damped critically (omega = {omega:.4g} rad/s) for 8/omega
fix             heave all viscous {gamma:.6g}
run             {damp_steps}
unfix           heave
# --- floating at rest, fracture on, no added damping: the level must not drift
variable        zc equal xcm(all,z)
thermo_style    custom step time v_zc ke f_hidem_beam[5] f_hidem_beam[1] atoms
thermo_modify   format float %.12g lost error
thermo          {every}
run             {steps}
print           "LONGRUN zc $(v_zc:%.12g) ke $(ke:%.6g) intact $(f_hidem_beam[5]) atoms $(atoms)"
"""
    )
    return deck, info


def drift(log_text: str) -> dict:
    """Drift of the mean level (m) between the first and last tenth of the last
    run, with the checks."""
    th = [b for b in parse_thermo(log_text) if "v_zc" in b][-1]
    z = np.asarray(th["v_zc"], float)
    n = max(1, len(z) // 10)
    return {
        "drift_m": float(z[-n:].mean() - z[:n].mean()),
        "z_first_m": float(z[:n].mean()),
        "z_range_m": float(z.max() - z.min()),
        "rows": len(z),
        "finite": bool(np.all(np.isfinite(z)) and np.all(np.isfinite(th["KinEng"]))),
        "atoms_kept": bool(np.all(th["Atoms"] == th["Atoms"][0])),
        "breaks": int(th["f_hidem_beam[1]"][-1]),
        "ke_max_J": float(np.max(th["KinEng"])),
        "ke_end_J": float(th["KinEng"][-1]),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--out", default=str(HERE / "out" / "longrun.md"))
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        deck, info = floating_deck(Path(tmp), args.steps)
        t0 = time.perf_counter()
        run_deck(deck, tmp, np=args.np, name="in.longrun")
        wall = time.perf_counter() - t0
        r = drift((Path(tmp) / "log.lammps").read_text())
    ok = abs(r["drift_m"]) <= TOL_M and r["finite"] and r["atoms_kept"] and r["breaks"] == 0
    sim = args.steps * info.dt
    lines = [
        "## Long run: floating level of the `tiny` preset",
        "",
        f"{platform.node()}, {cpu_model()}, {os.cpu_count()} cores, LAMMPS 22Jul2025 (PyPI wheel), "
        f"{datetime.date.today().isoformat()}, {args.np} rank(s). Sea-ice `tiny` ({info.n_atoms} particles, "
        f"{info.n_bonds} beams), settled with fracture off, then {args.steps:.3g} steps with fracture on, "
        f"dt = {info.dt:.4e} s ({sim:.4g} s simulated), no loading, contacts off. Drift = mean of xcm(z) over "
        "the last tenth minus the first tenth.",
        "",
        "| steps | simulated (s) | wall (s) | mean level z (m) | drift (m) | tolerance (m) | "
        "range of z (m) | max KE (J) | final KE (J) | breaks | atoms kept | finite | result |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        f"| {args.steps:.3g} | {sim:.4g} | {wall:.0f} | {r['z_first_m']:.6f} | {r['drift_m']:.2e} | "
        f"{TOL_M:g} | {r['z_range_m']:.2e} | {r['ke_max_J']:.3g} | {r['ke_end_J']:.3g} | {r['breaks']} | "
        f"{'yes' if r['atoms_kept'] else 'NO'} | {'yes' if r['finite'] else 'NO'} | "
        f"{'met' if ok else 'NOT met'} |",
    ]
    write_report(args.out, "\n".join(lines))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
