"""The neural network controller (NNC) as a policy for :class:`blindfold.PegInHoleEnv`.

``Nnc`` runs the controller's own decision policy (the Rust ``Policy`` that ``blindfold insert`` runs), one step at a
time. Two profiles:

- ``"default"``: the default controller (``configs/default.toml``, ``policy.kind = "exploring"``). The network ranks
  every motion; a motion that would bring the arm back to a commanded pose already visited in this episode is skipped
  for the next-ranked one; a lateral or angular step that reverses the previous one on its axis is made at half its
  size (so an action has a *step fraction* in (0, 1]); it learns the corrections (pairs eq. 1 accepts for a motion the
  network would not have made as it was) with their step fraction and depth, and stops recalling learned categories
  that misled more often than they helped.
- ``"paper"``: the paper's NNC (``configs/paper.toml``): the network's first choice at full step; every pair the
  pattern-motion selection module accepts (eq. 1: F_after < 0.1 F_before, never along Z, never in free space, never in
  the error zone) is learned.

``act(obs)`` returns the motion and keeps its step fraction in ``last_step_fraction`` (``act_sized`` returns both);
the policy takes the action as executed and tracks the commanded pose, the step count and the net descent from the
actions it returned, as the robot's own proprioception (nothing comes from the cell's ground truth).
``learn(obs, action, obs_after)`` hands the outcome of that action to the policy. Execute each action at its step
fraction (``env.unwrapped.step_sized(action, fraction)``; ``run_episode`` does) and call ``learn`` after every step,
also with learning off: the default controller's memory of visited poses and reversed axes is updated there.

With the same profile on both sides, ``Nnc`` on ``PegInHoleEnv`` makes the motions and step fractions ``blindfold
insert`` makes, except where the Rust insertion loop steps in itself: the default profile lifts the arm and retries
after the error zone or a limit cycle (a commanded pose visited 3 times), which the environment ends as an episode
(error zone) or does not detect (limit cycle), and it stops a motion the safety decorators of its cell refuse
(``[safety]``: the workspace box, hard force limits), which the environment's step does not apply. The paper's
profile has no recoveries. The per-step API cannot make those
recoveries (a lift is the loop's motion, not the policy's decision, and the environment ends an episode in the
error zone); :meth:`Nnc.insert` runs the whole insertion loop of ``blindfold insert`` instead, lifts included, with
this policy on the environment's simulator, and returns the insertion record.
"""

from __future__ import annotations

import json
import os

import numpy as np

from . import _native

PROFILES = ("default", "paper")


def profile_config(profile):
    """The controller configuration (TOML text) of a named profile: ``configs/paper.toml`` for ``"paper"``, ``None``
    (every key at its default: the default controller) for ``"default"``."""
    _check_profile(profile)
    return _native.profile_toml(profile)


def _check_profile(profile):
    if profile not in PROFILES:
        raise ValueError(f"profile = {profile!r}: expected one of {list(PROFILES)}")


def _pattern(obs, name):
    a = np.asarray(obs)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"{name} must be numeric, got dtype {a.dtype}")
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.shape != (6,):
        raise ValueError(f"{name} must have shape (6,) (the scaled F/T pattern), got {a.shape}")
    return a


def _force(v, name):
    if v is None:
        return None
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} = {v!r} must be a number (F of eq. 2) or None")
    return float(v)


def _action(action):
    if isinstance(action, np.ndarray) and action.shape == ():
        action = action.item()
    if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)) or not 0 <= action < 12:
        raise ValueError(f"action {action!r} is not a primitive motion: expected an integer in 0..12")
    return int(action)


class Nnc:
    """The NNC: its decision policy over its knowledge (the PKB, then what it learns) (see the module docs).

    Parameters
    ----------
    profile : {"default", "paper"}
        The controller: ``"default"`` the default (exploring) controller, ``"paper"`` the paper's NNC.
    pkb : None, path, or JSON text
        The primitive knowledge base; None is the shipped one (``data/pkb.json``).
    learning : bool
        On-line learning (``blindfold insert --learning on|off``).
    config : str or None
        Controller configuration as TOML text, instead of a profile (its ``policy.kind`` picks the policy).

    Attributes
    ----------
    last_step_fraction : float or None
        The step fraction of the action ``act`` returned last, in (0, 1] (always 1 for the paper's NNC).
    episode_step_fractions : list of float
        The step fractions of the actions of the last ``run_episode``.
    """

    def __init__(self, profile="default", pkb=None, learning=True, config=None):
        if config is None:
            _check_profile(profile)
        if pkb is not None and not (isinstance(pkb, str) and pkb.lstrip().startswith("{")):
            with open(os.fspath(pkb), encoding="utf-8") as f:  # a path; JSON text is passed as it is
                pkb = f.read()
        self.profile = profile if config is None else None
        self._policy = _native.NncPolicy(config, pkb, bool(learning), profile if config is None else "default")
        self.last_step_fraction = None
        self.episode_step_fractions = []

    @property
    def policy(self):
        """The decision policy: ``"exploring"`` (the default controller) or ``"paper"``."""
        return self._policy.policy_name

    def act_sized(self, obs, force_n=None):
        """The policy's decision on the pattern ``obs``: ``(motion, step_fraction)``, the motion 0..12 in PKB order and
        the fraction of the primitive step to make it at, in (0, 1]. The action is taken as executed (the commanded
        pose moves by it). ``force_n``: F of eq. (2) of the reading (``info["force_n"]``); recomputed from the
        pattern when absent."""
        a, f = self._policy.act(_pattern(obs, "obs"), _force(force_n, "force_n"))
        self.last_step_fraction = f
        return a, f

    def act(self, obs, force_n=None):
        """The motion (0..12, PKB order) the policy chooses for the pattern ``obs``; its step fraction is in
        ``last_step_fraction`` (see :meth:`act_sized`)."""
        return self.act_sized(obs, force_n)[0]

    def learn(self, obs, action, obs_after, force_before=None, force_after=None):
        """Hands the outcome of the action ``act`` returned last to the policy, which learns ``(obs, action)`` when
        the selection module lets it; returns whether a pair was learned. ``action`` must be that action (ValueError
        otherwise, or without a preceding ``act``).

        ``force_before``/``force_after``: F of eq. (2) of the two readings (``info["force_n"]`` of the environment);
        recomputed from the patterns when absent."""
        return self._policy.learn(_pattern(obs, "obs"), _action(action), _pattern(obs_after, "obs_after"),
                                  _force(force_before, "force_before"), _force(force_after, "force_after"))

    def new_episode(self, geometry=None, seed=None):
        """Starts an episode: the policy forgets its per-episode memory and the commanded pose, step count and net
        descent restart at 0; the knowledge is kept. ``geometry`` and ``seed`` are recorded with the pairs learned
        (provenance only)."""
        self._policy.new_episode(geometry, None if seed is None else int(seed))

    @property
    def categories(self):
        """Committed ARTa categories."""
        return self._policy.categories

    @property
    def learned_pairs(self):
        """Pairs learned on-line so far."""
        return self._policy.learned_pairs

    @property
    def net_descent(self):
        """Net descent of the actions returned in this episode (Z- minus Z+ steps)."""
        return self._policy.net_descent

    @property
    def commanded(self):
        """The commanded pose relative to the episode's start, ``[x, y, z]`` m and ``[rx, ry, rz]`` rad: the sum of the
        increments of the actions returned in this episode."""
        return np.asarray(self._policy.commanded)

    def insert(self, env, seed=None, options=None):
        """One whole insertion by the insertion loop of ``blindfold insert`` (Rust) with this policy, on the simulator
        of ``env`` (a :class:`blindfold.PegInHoleEnv` made with the same profile or configuration, possibly wrapped):
        the trial set up as ``env.reset(seed=seed, options=options)`` would, the cell inside the command line's
        safety decorators, and the loop's own interventions included: the lift-and-retry recoveries from the error
        zone and from limit cycles, the limit-cycle stop, the step budget. The policy learns as in
        :meth:`run_episode` and keeps what it learned. Returns the insertion record (a dict: what ``blindfold insert
        --json`` writes, without the run information): ``outcome``, ``success``, ``trace`` (every step: ``motion``,
        ``step_fraction``, ``recovery`` for a lift step, the forces), ``new_patterns``, ... The step fractions of the
        motions are also in ``episode_step_fractions``. The environment's episode is over afterwards: ``reset`` it
        before stepping."""
        from ._env import _check_options  # the environment's module imports this one

        base = env.unwrapped
        trial = _check_options(options or {}, base._defaults)
        if seed is None:  # as an unseeded reset draws the trial seed
            seed = int(base.np_random.integers(0, 2**63 - 1))
        record = json.loads(self._policy.insert(base._sim, trial["geometry"], trial["offset_mm"][0],
                                                trial["offset_mm"][1], trial["rz_deg"], int(seed)))
        self.episode_step_fractions = [s["step_fraction"] for s in record["trace"] if s["motion"] is not None]
        return record

    def run_episode(self, env, seed=None, options=None):
        """One episode on ``env`` (a :class:`blindfold.PegInHoleEnv` with ``observation="pattern"``, possibly
        wrapped): act, step at the action's fraction (``env.unwrapped.step_sized``, so wrappers' ``step`` is
        bypassed), learn, until terminated or truncated. Returns ``(actions, info)`` with the final ``info``; the
        step fractions are in ``episode_step_fractions``."""
        obs, info = env.reset(seed=seed, options=options)
        self.new_episode(info.get("geometry"), info.get("seed"))
        step = env.unwrapped.step_sized
        actions, fractions = [], []
        self.episode_step_fractions = fractions
        if info["outcome"] != "running":  # in the error zone (or a fault) before any motion
            return actions, info
        while True:
            a, f = self.act_sized(obs, info["force_n"])
            obs_after, _, terminated, truncated, info_after = step(a, f)
            actions.append(a)
            fractions.append(f)
            # As the insertion loop: every valid reading after a motion goes to the policy (a saturated sensor or a
            # fault gives none).
            if info_after["outcome"] != "cell_fault" and not info_after["saturated"]:
                self.learn(obs, a, obs_after, info["force_n"], info_after["force_n"])
            obs, info = obs_after, info_after
            if terminated or truncated:
                return actions, info
