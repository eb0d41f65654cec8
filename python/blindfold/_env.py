"""The simulated peg-in-hole cell as a Gymnasium environment (``blindfold/PegInHole-v0``).

Each step is one primitive motion of the paper (``Discrete(12)``, PKB order: X+ X- Y+ Y- Z+ Z- Rx+ Rx- Ry+ Ry-
Rz+ Rz-) on the Rust simulator, followed by one wrist reading. ``step`` makes full primitive steps; the default
controller also makes fractions of a step (it halves reversing steps), which ``env.unwrapped.step_sized(action,
fraction)`` executes with the same code (``info["step_fraction"]`` says which was made). The observation is what the NNC sees: the F/T
pattern scaled into [0, 1] per component (0.5 = no load, the sensor range at 0 and 1), or with
``observation="wrench"`` the same reading in SI units (N, N m, moments about the tool centre point).

``reset(seed=s, options={"geometry": ..., "offset_mm": [dx, dy], "rz_deg": r})`` sets up the trial exactly as
``blindfold insert --geometry ... --offset dx,dy,r --seed s`` does, so the NNC's motions and readings are the same on
both sides. An episode is ``terminated`` when inserted (the controller's end condition: 50 net Z- steps), in the
error zone (F >= F_limit or a saturated sensor: the motion that led there is the last) or on a cell fault; it is
``truncated`` at the step budget (300 motions). Rewards: -0.01 per motion, +1 on insertion, -1 in the error zone or
on a fault. ``info`` holds the ground truth (``contact_state``, ``depth_mm``), ``force_n`` (F of eq. 2), the
``outcome`` and the counts.

The cell is the one ``blindfold insert`` drives, inside the same safety decorators with the configuration's
``[safety]`` limits: an action that pushes past a hard force or moment limit, or moves the tool out of the workspace
box around the approach pose (+-10 mm in x and y, +-60 mm in z, +-15 degrees by default), ends the episode on a cell
fault, and ``info["fault_kind"]`` says which (``"force-limit"``, ``"workspace-limit"``, ``"motion-limit"``, ...),
with ``info["fault"]`` the message.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _native
from ._nnc import profile_config

MOTION_NAMES = tuple(_native.MOTION_NAMES)
_OPTIONS = ("geometry", "offset_mm", "rz_deg")
_GEOMETRIES = ("circular", "square", "radiused-square")


class PegInHoleEnv(gym.Env):
    """Force-guided peg-in-hole insertion on the simulated cell (see the module docs)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        observation="pattern",
        geometry="circular",
        offset_mm=(0.0, 0.0),
        rz_deg=0.0,
        max_steps=None,
        profile="default",
        nnc_config=None,
        sim_config=None,
        render_mode=None,
    ):
        if observation not in ("pattern", "wrench"):
            raise ValueError(f"observation = {observation!r}: expected 'pattern' or 'wrench'")
        if render_mode is not None:
            raise ValueError(f"render_mode = {render_mode!r}: this environment does not render")
        if max_steps is not None and (isinstance(max_steps, bool) or not isinstance(max_steps, Integral) or max_steps < 1):
            raise ValueError(f"max_steps = {max_steps!r} must be an integer >= 1")
        self._defaults = _check_options({"geometry": geometry, "offset_mm": offset_mm, "rz_deg": rz_deg}, {})
        toml = nnc_config if nnc_config is not None else profile_config(profile)
        self._sim = _native.SimEnv(toml, sim_config, None if max_steps is None else int(max_steps))
        self.observation = observation
        self.render_mode = None
        self.action_space = spaces.Discrete(12)
        if observation == "pattern":
            self.observation_space = spaces.Box(0.0, 1.0, shape=(6,), dtype=np.float64)
        else:
            r = np.asarray(self._sim.ranges, dtype=np.float64)
            self.observation_space = spaces.Box(-r, r, shape=(6,), dtype=np.float64)
        self.max_steps = self._sim.max_steps

    def _obs(self, pattern, wrench):
        return pattern if self.observation == "pattern" else wrench

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        trial = _check_options(options or {}, self._defaults)
        if seed is None:
            # Unseeded: a trial seed from the environment's generator (seeded resets use the seed itself, as
            # `blindfold insert --seed` does).
            seed = int(self.np_random.integers(0, 2**63 - 1))
        pattern, wrench, info = self._sim.reset(
            trial["geometry"], trial["offset_mm"][0], trial["offset_mm"][1], trial["rz_deg"], int(seed)
        )
        info["seed"] = int(seed)
        info.update({k: trial[k] for k in _OPTIONS})
        return self._obs(pattern, wrench), info

    def step(self, action):
        """One primitive motion at its full step (the action space: ``Discrete(12)``)."""
        return self._step(action, 1.0)

    def step_sized(self, action, fraction):
        """One primitive motion at ``fraction`` of its step, in (0, 1] (ValueError otherwise): the default controller
        halves reversing steps (:attr:`blindfold.Nnc.last_step_fraction`). Otherwise as :meth:`step` (the same code):
        a fractional step counts as one motion, a Z step as one step of the net descent, as the controller counts them.
        Not part of the Gymnasium API: on a wrapped environment call ``env.unwrapped.step_sized``."""
        if (isinstance(fraction, (bool, np.bool_)) or not isinstance(fraction, (Real, np.floating, np.integer))
                or not 0.0 < float(fraction) <= 1.0):
            raise ValueError(f"fraction = {fraction!r} is not a step fraction in (0, 1]")
        return self._step(action, float(fraction))

    def _step(self, action, fraction):
        if isinstance(action, np.ndarray) and action.shape == ():
            action = action.item()
        if isinstance(action, (bool, np.bool_)) or not isinstance(action, (Integral, np.integer)) or not 0 <= action < 12:
            raise ValueError(f"action {action!r} is not a primitive motion: expected an integer in 0..12 (Discrete(12))")
        pattern, wrench, reward, terminated, truncated, info = self._sim.step(int(action), fraction)
        return self._obs(pattern, wrench), reward, terminated, truncated, info


def _check_options(options, defaults):
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict, got {type(options).__name__}")
    unknown = sorted(set(options) - set(_OPTIONS))
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}: expected any of {list(_OPTIONS)}")
    out = dict(defaults)
    if "geometry" in options:
        g = options["geometry"]
        if g not in _GEOMETRIES:
            raise ValueError(f"geometry = {g!r}: expected one of {list(_GEOMETRIES)}")
        out["geometry"] = g
    if "offset_mm" in options:
        o = options["offset_mm"]
        try:
            dx, dy = (float(v) for v in o)
        except (TypeError, ValueError):
            raise ValueError(f"offset_mm = {o!r}: expected two numbers [dx, dy] in mm") from None
        if not (math.isfinite(dx) and math.isfinite(dy)):
            raise ValueError(f"offset_mm = {o!r} must be finite")
        out["offset_mm"] = [dx, dy]
    if "rz_deg" in options:
        r = options["rz_deg"]
        if isinstance(r, bool) or not isinstance(r, (Real, np.floating, np.integer)) or not math.isfinite(float(r)):
            raise ValueError(f"rz_deg = {r!r}: expected a finite number of degrees")
        out["rz_deg"] = float(r)
    return out
