"""The `gull` command line. Sub-commands only parse arguments and call modules."""

from __future__ import annotations

import argparse
import sys

__all__ = ["main"]


def _cmd_reproduce(args) -> int:
    from .reproduce import format_summary, reproduce

    summary = reproduce(
        args.out, args.flight, v0=None if args.v0 is None else tuple(args.v0),
        dt=args.dt, force=args.force, progress=not args.no_progress,
    )
    print(format_summary(summary))
    print(f"wrote {args.out}/summary.json, sweep.csv and figures")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gull", description="gull-landing: the seagull landing study as software")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("reproduce", help="reproduce the paper's Sec. 3.2 (sweep, patterns, fit) and its figures")
    p.add_argument("--out", default="results/reproduce", help="output directory (default: %(default)s)")
    p.add_argument("--flight", default=None, help="flight CSV (default: the bundled reference reconstruction)")
    p.add_argument("--v0", type=float, nargs=2, metavar=("VX", "VZ"), default=None,
                   help="initial velocity [m/s] (default: Table 1 for the reference flight, else from the flight)")
    p.add_argument("--dt", type=float, default=0.00015, help="RK4 step [s] (default: %(default)s)")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=_cmd_reproduce)

    from .kinematics_cli import add_track_parser  # `gull track` (field pipeline)

    add_track_parser(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileExistsError, FileNotFoundError) as exc:
        print(f"gull {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
