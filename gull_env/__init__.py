"""gull-landing: the landing of a seagull (Eisaki et al.) as research software.

The physics core (params, coefficients, physics) is shared by the simulation,
the sweep and the environments. Importing this package never imports torch or
stable-baselines3.
"""

from .coefficients import FlatPlateCoefficients, PaperCoefficients, make_coefficients
from .flight import Flight, load_flight, load_reference_flight, save_flight
from .params import TABLE1_V0_MPS, GullParams
from .physics import Trajectory, simulate
from .sweep import SweepResult, sweep

__version__ = "0.1.0"

__all__ = [
    "GullParams", "TABLE1_V0_MPS", "PaperCoefficients", "FlatPlateCoefficients", "make_coefficients",
    "Flight", "load_flight", "load_reference_flight", "save_flight", "simulate", "Trajectory",
    "sweep", "SweepResult", "__version__",
]


def _register() -> None:
    """Register GullLanding-v0 with Gymnasium (idempotent; runs on import)."""
    from gymnasium.envs.registration import register, registry

    if "GullLanding-v0" not in registry:
        register(
            id="GullLanding-v0",
            entry_point="gull_env.env:GullLandingEnv",
            vector_entry_point="gull_env.vector_env:GullLandingVectorEnv",
        )


_register()
