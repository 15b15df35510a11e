"""Figure 4 of the study from a pyhidem run: G(d), eta(d) and eta/G with the
theory (eqs. 1-3, the critical power law, the post-fragmentation exponential).

    python analysis/figure4.py RUN_DIR [RUN_DIR ...] [--out figure4.png]

Each RUN_DIR must hold probe logs (``pyhidem probe RUN_DIR``); several runs
(e.g. three seeds, as in the study) are pooled into one figure and one fit.
Writes the figure and prints the fitted parameters (SI units).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from pyhidem import figures, theory  # noqa: E402
from pyhidem.rheology import analyze  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--out", default="figure4.png")
    args = ap.parse_args(argv)
    rows = [r for run in args.runs for r in analyze(run, fit=False)]
    d = np.array([r.d for r in rows])
    # resolved values only (nan otherwise); lower bounds of eta are drawn, never fitted
    G = np.array([r.G_Pa for r in rows])
    eta = np.array([r.eta_Pa_s for r in rows])
    lower = np.array([r.eta.status == "lower_bound" for r in rows])
    ok = eta > 0
    fit = None
    try:
        fit = theory.fit_run(d[ok], G[ok], np.where(lower, np.nan, eta)[ok])
        print(json.dumps(fit.to_dict(), indent=1, default=str))
    except theory.TheoryError as exc:
        print(f"no theory fit: {exc}")
    path = figures.figure4(
        d[ok],
        G[ok],
        eta[ok],
        fit if fit is not None else figures.NoFit(),
        args.out,
        eta_lower=lower[ok],
        G_inf=np.array([r.G_affine.value for r in rows])[ok],
        title=", ".join(Path(r).name for r in args.runs),
    )
    print(f"wrote {path} ({int(ok.sum())} probed levels from {len(args.runs)} run(s))")
    return 0


if __name__ == "__main__":
    sys.exit(main())
