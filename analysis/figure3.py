"""Figure 3 of the study from a pyhidem run with per-atom dumps: fragment
sizes n(s), ridge keel depths n(h), local strain change n(de) over a window,
and the power spectrum P(k) of the fracture pattern, each with its fit and the
observed law; plus the damage and strain maps (Figure 2c/d).

    python analysis/figure3.py RUN_DIR [--step N] [--window 30] [--out DIR]

The run must have been written with dumps (``pyhidem deck ... --set dump_every=N``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from pyhidem.figures import statistics_figures  # noqa: E402
from pyhidem.runstats import run_statistics  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run")
    ap.add_argument("--step", type=int, default=None, help="dump step (default: the last)")
    ap.add_argument("--window", type=float, default=30.0, help="strain window, s")
    ap.add_argument("--out", default=None, help="folder for the PNGs (default: the run folder)")
    args = ap.parse_args(argv)
    out = Path(args.out or args.run)
    out.mkdir(parents=True, exist_ok=True)
    st = run_statistics(args.run, step=args.step, window=args.window)
    fig = statistics_figures(st, out, title=f"{Path(args.run).name}: step {st.step}, d = {st.damage:.3f}")
    for name, f in getattr(fig, "fits", {}).items():
        print(f"{name}: {f}")
    print(f"wrote {out / 'figure3.png'}, damage_map.png, strain_map.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
