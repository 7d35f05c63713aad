"""Regenerate gull_env/data/reference_flight.csv, the reference RECONSTRUCTION.

The choices behind it are the defaults of gull_env.paper.reference_flight.TruthChoices.
Usage: python scripts/make_reference_flight.py [--out PATH] [--force]
"""

import argparse

from gull_env.core.flight import REFERENCE_FLIGHT_PATH, save_flight
from gull_env.paper.reference_flight import reconstruct_reference_flight

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default=str(REFERENCE_FLIGHT_PATH))
parser.add_argument("--force", action="store_true", help="replace an existing file")
args = parser.parse_args()
path = save_flight(args.out, reconstruct_reference_flight(), overwrite=args.force)
print(f"wrote {path}")
