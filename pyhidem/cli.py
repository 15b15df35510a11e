"""The ``pyhidem`` console script."""
from __future__ import annotations

import argparse
import sys

from . import __version__


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="pyhidem",
                                 description="First-principles ice fracture in stock LAMMPS.")
    ap.add_argument("--version", action="version", version=f"pyhidem {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="command")
    sub.add_parser("plugin", help="print the folder of the LAMMPS plugin (for LAMMPS_PLUGIN_PATH)")
    sub.add_parser("demo", help="run the demo scene and print what it measured", add_help=False)
    args, rest = ap.parse_known_args(argv)
    if args.command == "plugin":
        from .engine import plugin_dir
        print(plugin_dir())
        return 0
    if args.command == "demo":
        from .demo import main as demo_main
        return demo_main(rest)
    ap.print_help()
    return 0 if args.command is None else 2


if __name__ == "__main__":
    sys.exit(main())
