"""Step-strain (stress relaxation) probe of a run's checkpoints: an experiment,
not yet part of ``pyhidem probe``.

    python analysis/step_strain.py RUN_DIR [--strain 1e-5] [--levels d0.891 d0.225] [--out step_strain.png]

From each checkpoint the whole ice is compressed along y by ``strain`` in one
affine step (``displace_atoms ... ramp``: no wave has to cross the domain), the
boundary's rest position moved with it, and the internal (virial) stress
``sigma_y - sigma_x`` of all particles is followed for 200 steps. The
relaxation modulus is G(t) = delta(sigma_y - sigma_x)(t) / strain: G(0+) is
the unrelaxed (affine) stiffness, its decay shows how fast the ice relaxes
(a solid keeps a plateau; rubble that flows relaxes to zero in about eta/G).
A bare ``displace_atoms`` does not load the contacts' friction springs (they
live in LAMMPS's contact history, see :class:`pyhidem.probes.AffineStep`), so
in rubble G(0+) here is short of the affine stiffness (0.77-0.80 of it in the
demo's rubble); in intact ice the beams carry it and the two agree.

Why: the boundary G probe (``pyhidem probe``) needs the stress to cross the
domain and to hold for transits; fragmented ice relaxes faster than that (see
README, issue #5), so it measures no stiffness there. Prints a table (SI) and
writes a plot of G(t).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from pyhidem.dumps import parse_thermo  # noqa: E402
from pyhidem.launch import run_deck  # noqa: E402

HOLD_STEPS = 60
AFTER_STEPS = 200


def step_deck(probe_G_text: str, strain: float) -> str:
    """The G probe deck of a run turned into the step-strain experiment."""
    head = probe_G_text[: probe_G_text.index("run             0 post no")]
    head = re.sub(r"^variable\s+rest equal .*$", "variable        rest equal v_rest0", head, flags=re.M)
    head = re.sub(r" log probes/breaks\.G\.\$\{tag\}\.txt log/every \d+", "", head)
    return (
        head
        + f"""
# internal stress of the ice: per-atom virial summed, over the footprint volume
compute         sa all stress/atom NULL virial
compute         sr all reduce sum c_sa[1] c_sa[2]
variable        vice equal v_area_y*v_Ly0
variable        vdiff equal (c_sr[1]-c_sr[2])/v_vice
thermo_style    custom step v_simt v_vdiff v_damage f_hidem_beam[1]
thermo_modify   format float %.10g
thermo          2
run             {HOLD_STEPS}
variable        yl equal $(xcm(plo,y))
variable        yh equal $(xcm(phi,y))
variable        yc equal $(0.5*(v_yl+v_yh))
displace_atoms  all ramp y $({strain!r}*(v_yc-v_yl)) $(-{strain!r}*(v_yh-v_yc)) y ${{yl}} ${{yh}} units box
variable        rest equal v_rest0+{strain!r}
run             0 post no
run             {AFTER_STEPS}
"""
    )


def measure(run_dir: Path, level: str, strain: float) -> dict:
    deck = step_deck((run_dir / "probe_G.lammps").read_text(), strain)
    log = f"probes/step.{level}.log"
    run_deck(
        deck,
        run_dir,
        name="probe_step.lammps",
        log=log,
        variables={"ckpt": f"checkpoints/ckpt.{level}.restart", "tag": level},
    )
    blocks = [b for b in parse_thermo((run_dir / log).read_text()) if "v_vdiff" in b]
    hold, zero, after = blocks[-3], blocks[-2], blocks[-1]
    s0 = float(hold["v_vdiff"][-1])  # the state just before the step (same instant)
    t = np.asarray(after["v_simt"], float) - float(zero["v_simt"][0])
    G_t = (np.asarray(after["v_vdiff"], float) - s0) / strain
    return {
        "level": level,
        "d0": float(hold["v_damage"][0]),
        "d1": float(after["v_damage"][-1]),
        "sigma_Pa": s0,
        "G0_Pa": (float(zero["v_vdiff"][0]) - s0) / strain,
        "t_s": t,
        "G_t": G_t,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run")
    ap.add_argument("--strain", type=float, default=1e-5, help="affine compression along y (1)")
    ap.add_argument("--levels", nargs="*", help="checkpoint tags (default: all)")
    ap.add_argument("--out", default="step_strain.png")
    args = ap.parse_args(argv)
    run_dir = Path(args.run)
    levels = args.levels or sorted(
        (p.name[len("ckpt.") : -len(".restart")] for p in (run_dir / "checkpoints").glob("ckpt.d*.restart")),
        key=lambda s: -float(s[1:]),
    )
    rows = [measure(run_dir, lv, args.strain) for lv in levels]
    print(
        f"{'d':>7} {'d end':>7} {'sigma (Pa)':>11} {'G(0+) (Pa)':>11} {'G(5 ms)':>10} {'G(20 ms)':>10} "
        f"{'G(end)':>10} {'t_1/e (s)':>10}"
    )
    for r in rows:
        at = [float(np.interp(x, r["t_s"], r["G_t"])) for x in (0.005, 0.02)]
        below = np.nonzero(r["G_t"] < r["G0_Pa"] / np.e)[0]
        t_e = f"{r['t_s'][below[0]]:10.3g}" if below.size else f"{'> run':>10}"
        print(
            f"{r['d0']:7.4f} {r['d1']:7.4f} {r['sigma_Pa']:11.4g} {r['G0_Pa']:11.4g} {at[0]:10.3g} "
            f"{at[1]:10.3g} {r['G_t'][-1]:10.3g} {t_e}"
        )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for r in rows:
        ax.plot(r["t_s"] * 1e3, r["G_t"], label=f"d = {r['d0']:.3f}")
    ax.set(
        xlabel="time after the step (ms)",
        ylabel="G(t) = delta(sigma_y - sigma_x) / strain (Pa)",
        title=f"step strain {args.strain:g} along y, {run_dir.name}",
    )
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"figure: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
