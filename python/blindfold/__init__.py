"""Blindfold from Python: Fuzzy ARTMAP as scikit-learn estimators, the peg-in-hole cell as a Gymnasium
environment, and the force-guided neural network controller as a policy.

- :class:`FuzzyARTMAP`, :class:`SimplifiedFuzzyARTMAP`: classifiers (``fit``, ``partial_fit``, ``predict``,
  ``score``, ``save``/``load`` in the Rust library's JSON).
- :class:`PegInHoleEnv`, registered as ``blindfold/PegInHole-v0``.
- :class:`Nnc`: the controller's decision policy (profile ``"default"``: the default exploring controller;
  ``"paper"``: the paper's NNC), ``act(obs)`` and ``learn(obs, action, obs_after)``.
"""

from ._artmap import FuzzyARTMAP, SimplifiedFuzzyARTMAP
from ._nnc import PROFILES, Nnc, profile_config
from ._env import MOTION_NAMES, PegInHoleEnv

__all__ = [
    "FuzzyARTMAP",
    "SimplifiedFuzzyARTMAP",
    "PegInHoleEnv",
    "Nnc",
    "MOTION_NAMES",
    "PROFILES",
    "profile_config",
]
__version__ = "0.1.0"


def _register():
    from gymnasium.envs.registration import register, registry

    if "blindfold/PegInHole-v0" not in registry:
        register(id="blindfold/PegInHole-v0", entry_point="blindfold._env:PegInHoleEnv")


_register()
