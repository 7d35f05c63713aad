"""`gull track`: two-camera 2-D tracks -> flight CSV (placeholder until the field pipeline lands)."""


def add_track_parser(sub) -> None:
    """Register the `track` sub-command (filled in by the field-pipeline work)."""
