"""python -m sweepls report MESH [-o OUT.html] [--compare OTHER ...]

(``sweepls report`` of the CLI runs this.)  Exit codes as the CLI's: 0 the
report was written; 2 a usage or input error (message on stderr, nothing
written under OUT)."""
from __future__ import annotations

import argparse
import sys
from typing import List, Optional


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sweepls", description="sweepls from Python.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser(
        "report",
        help="self-contained HTML quality report of hex meshes",
        description="Writes one self-contained HTML file (images embedded) for a .vtk/.vtu/.msh hex mesh: the "
        "boundary coloured by f_shape, a cut through the worst region with the worst hexes marked, the f_shape "
        "histogram, per-layer min/mean f_shape for sweeps, the summary table. --compare adds other meshes of the "
        "same volume, drawn on the same axes.",
    )
    r.add_argument("mesh", metavar="MESH")
    r.add_argument("-o", "--output", metavar="OUT", help="the HTML file (default: MESH with -report.html)")
    r.add_argument("--compare", metavar="OTHER", nargs="+", action="extend", default=[],
                   help="other meshes to show beside MESH (may be given several times)")
    r.add_argument("--labels", metavar="A,B,...", help="comma-separated names of MESH and the OTHERs "
                   "(default: their file names)")
    r.add_argument("--title", help="the page title")
    r.add_argument("--backend", choices=("reference", "opencl", "auto"), default="reference",
                   help="where the qualities are computed (default: reference)")
    return p


def main(argv: Optional[List[str]] = None) -> int:
    args = _parser().parse_args(argv)
    from . import SweeplsError, report

    meshes = [args.mesh, *args.compare]
    labels = args.labels.split(",") if args.labels else None
    try:
        out = report.build(meshes, labels=labels, output=args.output, title=args.title, backend=args.backend)
    except (SweeplsError, ValueError, OSError) as e:
        print(f"sweepls: error: {e}", file=sys.stderr)
        return 2
    print(f"sweepls report: wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
