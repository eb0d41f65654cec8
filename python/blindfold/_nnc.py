"""The paper's neural network controller (NNC) as a policy for :class:`blindfold.PegInHoleEnv`.

``act(obs)`` is the network's prediction for the scaled F/T pattern; ``learn(obs, action, obs_after)`` is the
pattern-motion selection module (eq. 1: learn when F_after < 0.1 F_before, never along Z, never in free space,
never in the error zone) followed by on-line learning of the pair. With the same profile on both sides,
``Nnc`` on ``PegInHoleEnv`` makes the motions ``blindfold insert`` makes.
"""

from __future__ import annotations

import os

import numpy as np

from . import _native

PROFILES = ("default", "paper")


def profile_config(profile):
    """The controller configuration (TOML text) of a named profile; ``None`` is the controller's defaults."""
    if profile not in PROFILES:
        raise ValueError(f"profile = {profile!r}: expected one of {list(PROFILES)}")
    return _native.profile_toml(profile)


def _pattern(obs, name):
    a = np.asarray(obs)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"{name} must be numeric, got dtype {a.dtype}")
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.shape != (6,):
        raise ValueError(f"{name} must have shape (6,) (the scaled F/T pattern), got {a.shape}")
    return a


class Nnc:
    """The NNC: knowledge (the PKB, then what it learns), the pattern scaling and the selection module.

    Parameters
    ----------
    profile : {"default", "paper"}
        The controller configuration (network parameters, thresholds, scaling).
    pkb : None, path, or JSON text
        The primitive knowledge base; None is the shipped one (``data/pkb.json``).
    learning : bool
        On-line learning (``blindfold insert --learning on|off``).
    config : str or None
        Controller configuration as TOML text, instead of a profile.
    """

    def __init__(self, profile="default", pkb=None, learning=True, config=None):
        toml = config if config is not None else profile_config(profile)
        if pkb is not None and not (isinstance(pkb, str) and pkb.lstrip().startswith("{")):
            with open(os.fspath(pkb), encoding="utf-8") as f:  # a path; JSON text is passed as it is
                pkb = f.read()
        self.profile = profile
        self._policy = _native.NncPolicy(toml, pkb, bool(learning))

    def act(self, obs):
        """The motion (0..12, PKB order) the network predicts for the pattern ``obs``."""
        return self._policy.act(_pattern(obs, "obs"))

    def learn(self, obs, action, obs_after, force_before=None, force_after=None):
        """Learns ``(obs, action)`` when the selection module says so; returns whether it did.

        ``force_before``/``force_after``: F of eq. (2) of the two readings (``info["force_n"]`` of the environment);
        recomputed from the patterns when absent."""
        if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)) or not 0 <= action < 12:
            raise ValueError(f"action {action!r} is not a primitive motion: expected an integer in 0..12")
        return self._policy.learn(_pattern(obs, "obs"), int(action), _pattern(obs_after, "obs_after"),
                                  force_before, force_after)

    def new_episode(self, geometry=None):
        """Marks the start of an episode (numbering of learned pairs); the knowledge is kept."""
        self._policy.new_episode(geometry)

    @property
    def categories(self):
        """Committed ARTa categories."""
        return self._policy.categories

    @property
    def learned_pairs(self):
        """Pairs learned on-line so far."""
        return self._policy.learned_pairs

    def run_episode(self, env, seed=None, options=None):
        """One episode on ``env`` (a :class:`blindfold.PegInHoleEnv` with ``observation="pattern"``): act, step,
        learn, until terminated or truncated. Returns ``(actions, info)`` with the final ``info``."""
        obs, info = env.reset(seed=seed, options=options)
        self.new_episode((options or {}).get("geometry"))
        actions = []
        while True:
            a = self.act(obs)
            obs_after, _, terminated, truncated, info_after = env.step(a)
            actions.append(a)
            if info_after["outcome"] not in ("error_zone", "cell_fault"):
                self.learn(obs, a, obs_after, info["force_n"], info_after["force_n"])
            obs, info = obs_after, info_after
            if terminated or truncated:
                return actions, info
