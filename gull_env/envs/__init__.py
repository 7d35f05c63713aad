"""The GullLanding environments: config -> kernel -> batch -> single and vector env.

* :mod:`.layout`: the names of the kernel's columns (state, observation, touchdown, reward);
* :mod:`.config`: :class:`LandingConfig`, every keyword argument validated;
* :mod:`.kernel`: the numba frame kernel and its :class:`KernelParams`;
* :mod:`.wind`: steady wind, gusts and Dryden turbulence;
* :mod:`.batch`: resets, noise and infos shared by both envs;
* :mod:`.landing_env` / :mod:`.landing_vector_env`: the Gymnasium interfaces;
* :mod:`.rendering`: pygame drawing (imported only when rendering).
"""

from .config import LandingConfig
from .landing_env import GullLandingEnv
from .landing_vector_env import GullLandingVectorEnv

__all__ = ["LandingConfig", "GullLandingEnv", "GullLandingVectorEnv"]
