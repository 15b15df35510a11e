"""Time-step sweep: the measured stability limit of a scene against the step
pyhidem predicts (the Verlet bound 2/omega from the stiffest mode) and the
default it uses (0.5 x that bound).

For each preset's tiny scene (beams with fracture off, contacts, gravity,
buoyancy, beam damping as in the decks) the settling phase is run for 3000
steps at multiples of the predicted bound; a step is stable when the run ends
without an error and the kinetic energy stays below 1e3 x its settling value.
Writes bench/out/timestep.md.
"""

from __future__ import annotations

import datetime
import os
import platform
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchutil import write_report  # noqa: E402

from pyhidem.deck import write_scene  # noqa: E402
from pyhidem.engine import lmp_executable  # noqa: E402
from pyhidem.scene import preset  # noqa: E402
from pyhidem.timestep import choose_timestep  # noqa: E402

FACTORS = (0.5, 0.75, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 2.0, 3.0)


def stable(name: str, dt: float, work: Path) -> tuple[bool, float]:
    scene = preset(name, "tiny", dt=dt, settle_time=3000 * dt)
    info = write_scene(scene, work)
    text = info.deck.read_text()
    cut = text.index("# --- loading")
    deck = text[:cut].replace("run             ", "thermo 100\nthermo_style custom step ke\nrun             ", 1)
    (work / "in.sweep").write_text(deck)
    proc = subprocess.run(
        [lmp_executable(), "-in", "in.sweep", "-log", "none", "-nocite"],
        cwd=work,
        capture_output=True,
        text=True,
        env=dict(os.environ, OMP_NUM_THREADS="1"),
    )
    kes = [float(m.group(1)) for m in re.finditer(r"^\s*\d+\s+([-+0-9.eE]+|nan|inf)\s*$", proc.stdout, re.M)]
    ok = proc.returncode == 0 and kes and all(k == k for k in kes)
    kmax = max(kes) if kes else float("inf")
    k_ref = max(kes[1:4]) if len(kes) > 4 else kmax
    return bool(ok and kmax < 1e3 * max(k_ref, 1e-30)), kmax


def main() -> int:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("sea-ice", "ice-shelf"):
            s = preset(name, "tiny")
            dt_default, bounds, reason = choose_timestep(s)
            bound = min(bounds.values())
            last_ok = None
            for f in FACTORS:
                ok, kmax = stable(name, f * bound, Path(tmp) / f"{name}-{f}")
                print(
                    f"{name:9s} dt = {f:4.1f} x bound = {f * bound:.3e} s: {'stable' if ok else 'UNSTABLE'}", flush=True
                )
                if ok:
                    last_ok = f
                else:
                    break
            rows.append((name, bound, dt_default, last_ok, f if not ok else None))
    lines = [
        "## Time-step sweep (measured stability limit against the prediction)",
        "",
        f"{platform.node()}, {datetime.date.today().isoformat()}; tiny presets, settling phase "
        "(beams without fracture, contacts, gravity, buoyancy, damping), 3000 steps per step size.",
        "",
        "| preset | predicted bound 2/omega (s) | default dt (s) | largest stable tried | first unstable | default / measured limit |",  # noqa: E501
        "|---|---|---|---|---|---|",
    ]
    for name, bound, dt, ok_f, bad_f in rows:
        measured = (ok_f or 0) * bound
        ratio = dt / measured if measured else float("nan")
        lines.append(
            f"| {name} | {bound:.3e} | {dt:.3e} | {ok_f} x bound | "
            f"{(str(bad_f) + ' x bound') if bad_f else '> ' + str(FACTORS[-1]) + ' x'} | "
            f"<= {ratio:.2f} |"
        )
    write_report(HERE / "out" / "timestep.md", "\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
