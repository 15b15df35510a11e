"""``make demo``: a small beam scene, run with stock ``lmp`` and the plugin,
with what it measured next to the analytic answers (SI units).

Later issues grow this into the full pipeline (compression, probes, G(d), eta(d)).
"""
from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

from .run import run_deck
from .validation import Cantilever, PullTest, read_break_log


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="pyhidem demo", description=__doc__)
    ap.add_argument("--out", default=None, help="folder for the runs (default: a temporary one)")
    args = ap.parse_args(argv)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="pyhidem-demo-"))
    rows = []

    t0 = time.perf_counter()
    c = Cantilever(n_beams=10)
    screen = run_deck(c.deck(), out / "cantilever")
    got = float(re.search(r"TIP_DEFLECTION_M (\S+)", screen).group(1))
    rows.append(("cantilever tip deflection, 10 beams, F = %.4g N" % c.load, "m",
                 c.expected(), got, abs(got / c.expected() - 1)))
    t_cant = time.perf_counter() - t0

    t0 = time.perf_counter()
    p = PullTest()
    run_deck(p.deck(), out / "pull")
    brk = read_break_log(out / "pull" / p.log)
    strain = brk[0]["strain"] if brk else float("nan")
    rows.append(("pull test: strain at break (eps_c = %g)" % p.eps_c, "-", p.eps_c, strain,
                 abs(strain / p.eps_c - 1)))
    t_pull = time.perf_counter() - t0

    print("\npyhidem demo: bond_style hidem/beam in stock LAMMPS (units si)\n")
    w = max(len(r[0]) for r in rows)
    print(f"{'quantity':{w}s}  {'unit':4s}  {'analytic':>14s}  {'measured':>14s}  {'rel. error':>10s}")
    for name, unit, ref, val, err in rows:
        print(f"{name:{w}s}  {unit:4s}  {ref:14.8g}  {val:14.8g}  {err:10.2e}")
    print(f"\npull test: one step adds a strain of {p.strain_per_step:.2e}; "
          f"the bond broke in step {brk[0]['step'] if brk else '-'} "
          f"(first step with strain > eps_c: {int(p.eps_c / p.strain_per_step) + 1})")
    print(f"run times: cantilever {t_cant:.2f} s, pull test {t_pull:.2f} s; decks and logs in {out}")
    ok = rows[0][4] < 5e-3 and p.eps_c < strain <= p.eps_c + p.strain_per_step * (1 + 1e-9)
    print("demo", "OK" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
