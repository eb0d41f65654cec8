"""The Gymnasium environment and the NNC policy, against the `blindfold insert` CLI."""

import json
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import blindfold
from blindfold import MOTION_NAMES, Nnc, PegInHoleEnv
from conftest import run_cli


@pytest.mark.parametrize("observation", ["pattern", "wrench"])
def test_check_env_passes(observation):
    env = PegInHoleEnv(observation=observation)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning of the checker is a failure here
        check_env(env, skip_render_check=True)


def test_registered_and_made_by_id():
    env = gym.make("blindfold/PegInHole-v0", max_steps=20)
    obs, info = env.reset(seed=3, options={"geometry": "square", "offset_mm": [-1.0, 0.5], "rz_deg": 2.0})
    assert env.observation_space.contains(obs) and env.action_space == gym.spaces.Discrete(12)
    assert info["geometry"] == "square" and info["seed"] == 3
    for key in ("contact_state", "depth_mm", "force_n", "outcome", "net_descent", "motions"):
        assert key in info


def test_the_same_seed_and_motions_give_the_same_readings():
    env = PegInHoleEnv()
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=7, options={"offset_mm": [-1.5, 1.0]})
        seq = [obs]
        for a in [5] * 12 + [0, 2, 5, 5]:
            obs, _, terminated, truncated, _ = env.step(a)
            seq.append(obs)
            if terminated or truncated:
                break
        runs.append(np.array(seq))
    assert np.array_equal(runs[0], runs[1])
    assert runs[0].min() < 0.5 or runs[0].max() > 0.5, "the peg touched something"


def test_truncated_at_the_step_budget_and_terminated_when_inserted():
    env = PegInHoleEnv(max_steps=5)
    env.reset(seed=1)
    for i in range(5):
        _, _, terminated, truncated, info = env.step(4)  # Z+: away from the block
        assert not terminated
    assert truncated and info["outcome"] == "step_budget"
    env = PegInHoleEnv()
    env.reset(seed=1)  # centred: 50 Z- go in
    for i in range(50):
        _, reward, terminated, truncated, info = env.step(5)
    assert terminated and not truncated and info["outcome"] == "inserted"
    assert reward == pytest.approx(0.99) and info["depth_mm"] > 20 and info["net_descent"] == 50
    with pytest.raises(ValueError, match="episode is over"):
        env.step(5)


def test_the_safety_decorators_end_an_episode_that_leaves_the_workspace(repo):
    """The environment's cell is the CLI's, inside the safety decorators: 0.5 mm steps of X+ leave the +-2.2 mm box of
    this configuration at the fifth step, which ends the episode on a cell fault that names the limit; the next
    reset re-arms the cell."""
    toml = (repo / "configs" / "default.toml").read_text()
    assert "workspace_mm = [10.0, 10.0, 60.0]" in toml
    env = PegInHoleEnv(nnc_config=toml.replace("workspace_mm = [10.0, 10.0, 60.0]", "workspace_mm = [2.2, 2.2, 60.0]"))
    env.reset(seed=1)
    env.step(4)  # Z+: off the block, into free space
    outcomes = []
    for _ in range(10):
        _, reward, terminated, truncated, info = env.step(0)  # X+
        outcomes.append(info["outcome"])
        if terminated or truncated:
            break
    assert outcomes == ["running"] * 4 + ["cell_fault"], outcomes
    assert terminated and not truncated and reward == pytest.approx(-1.01)
    assert info["fault_kind"] == "workspace-limit" and "workspace" in info["fault"], info
    assert info["motions"] == 5  # the refused motion is not made (one Z+ and four X+)
    _, info = env.reset(seed=1)
    assert info["outcome"] == "running" and "fault_kind" not in info
    _, _, terminated, _, info = env.step(4)
    assert not terminated, info


def insert_with_cli(cli, repo, tmp_path, profile, geometry, offset, seed, learning):
    out = tmp_path / f"insert-{profile}-{geometry}-{seed}-{learning}.json"
    args = ["insert", "--geometry", geometry, "--offset", ",".join(map(str, offset)), "--seed", seed,
            "--learning", learning, "--json", out]
    if profile == "paper":
        args += ["--config", repo / "configs" / "paper.toml"]  # without --config the CLI runs the default controller
    run_cli(cli, *args, check=False)  # exits 1 when the insertion fails; the record is written either way
    return json.loads(out.read_text())


# Cases for the step-by-step comparison with `blindfold insert` (geometry, offset mm and degrees, seed, learning).
INSERT_CASES = [
    ("circular", [-0.8, -0.4, 0.0], 1, "on"),
    ("circular", [-0.8, -0.4, 0.0], 1, "off"),
    ("square", [-2.5, -2.5, 0.0], 5, "on"),
    ("radiused-square", [1.2, -0.7, 3.0], 9, "on"),
]


@pytest.mark.parametrize("profile", ["paper", "default"])
@pytest.mark.parametrize("geometry, offset, seed, learning", INSERT_CASES)
def test_nnc_policy_makes_the_motions_of_blindfold_insert(blindfold_cli, repo, tmp_path, profile, geometry, offset,
                                                          seed, learning):
    """``Nnc`` on ``PegInHoleEnv`` makes the motions and step fractions of ``blindfold insert`` and sees its readings.

    The cases are ones where the Rust insertion loop does not step in itself: no lift-and-retry recovery and no
    limit-cycle stop (the default profile has both; the per-step API leaves them to the caller, and the environment
    ends an episode in the error zone; ``Nnc.insert`` runs them, see below). The first assertion checks that this
    still holds."""
    record = insert_with_cli(blindfold_cli, repo, tmp_path, profile, geometry, offset, seed, learning)
    assert not any(s["recovery"] for s in record["trace"]) and "limit" not in json.dumps(record["outcome"]), \
        "the insertion loop recovered or stopped a limit cycle: pick another case"
    steps = [s for s in record["trace"] if s["motion"] is not None]
    cli_motions = [s["motion"] for s in steps]
    cli_fractions = [s["step_fraction"] for s in steps]
    cli_forces = [s["force_before"] for s in steps]
    options = {"geometry": geometry, "offset_mm": offset[:2], "rz_deg": offset[2]}
    env = PegInHoleEnv(profile=profile)
    nnc = Nnc(profile=profile, learning=learning == "on")
    assert nnc.policy == ("paper" if profile == "paper" else "exploring")
    obs, info = env.reset(seed=seed, options=options)
    nnc.new_episode(geometry, seed)
    actions, fractions, forces, learned = [], [], [], 0
    while True:
        a, f = nnc.act_sized(obs, info["force_n"])
        assert nnc.last_step_fraction == f
        forces.append(info["force_n"])
        obs_after, _, terminated, truncated, info_after = env.unwrapped.step_sized(a, f)
        assert info_after["step_fraction"] == f
        actions.append(a)
        fractions.append(f)
        if info_after["outcome"] != "cell_fault" and not info_after["saturated"]:
            learned += nnc.learn(obs, a, obs_after, info["force_n"], info_after["force_n"])
        obs, info = obs_after, info_after
        if terminated or truncated:
            break
    assert [MOTION_NAMES[a] for a in actions] == cli_motions
    assert fractions == cli_fractions
    assert forces == cli_forces  # the same readings, bit for bit
    assert learned == record["new_patterns"] == nnc.learned_pairs
    assert (info["outcome"] == "inserted") == record["success"]
    assert nnc.net_descent == info["net_descent"]
    if profile == "paper":
        assert set(fractions) == {1.0}
    # run_episode is the same loop.
    again_nnc = Nnc(profile=profile, learning=learning == "on")
    again, final = again_nnc.run_episode(env, seed=seed, options=options)
    assert [MOTION_NAMES[a] for a in again] == cli_motions
    assert again_nnc.episode_step_fractions == cli_fractions
    assert again_nnc.learned_pairs == record["new_patterns"]


def test_the_default_profile_refines_steps_somewhere_in_these_cases(blindfold_cli, repo, tmp_path):
    """The equality above covers fractional steps: at least one case makes some (else it would test full steps
    only)."""
    env = PegInHoleEnv()
    fractions = []
    for geometry, offset, seed, learning in INSERT_CASES:
        nnc = Nnc(learning=learning == "on")
        options = {"geometry": geometry, "offset_mm": offset[:2], "rz_deg": offset[2]}
        nnc.run_episode(env, seed=seed, options=options)
        fractions += nnc.episode_step_fractions
    assert min(fractions) < 1.0


def test_learn_needs_the_action_act_returned():
    env = PegInHoleEnv()
    nnc = Nnc()
    obs, info = env.reset(seed=1, options={"offset_mm": [-0.8, -0.4]})
    with pytest.raises(ValueError, match="preceding act"):
        nnc.learn(obs, 5, obs)
    a = nnc.act(obs)
    after, *_ = env.step(a)
    with pytest.raises(ValueError, match="not the action act"):
        nnc.learn(obs, (a + 1) % 12, after)
    nnc.learn(obs, a, after)
    with pytest.raises(ValueError, match="preceding act"):
        nnc.learn(obs, a, after)  # once per act


def test_the_policy_tracks_the_commanded_pose_of_its_actions():
    nnc = Nnc(profile="paper")
    env = PegInHoleEnv(profile="paper")
    obs, info = env.reset(seed=1)  # centred: the PKB answers Z- in free space
    for _ in range(3):
        a = nnc.act(obs, info["force_n"])
        after, _, _, _, info = env.step(a)
        nnc.learn(obs, a, after)
        obs = after
    assert MOTION_NAMES[a] == "Z-" and nnc.net_descent == 3
    assert nnc.commanded[2] == pytest.approx(-1.5e-3)
    nnc.new_episode()
    assert nnc.net_descent == 0 and not nnc.commanded.any()


@pytest.mark.parametrize("fraction", [0.0, -0.5, 1.5, float("nan"), True, "half"])
def test_step_sized_rejects_a_fraction_outside_0_1(fraction):
    env = PegInHoleEnv()
    env.reset(seed=1)
    with pytest.raises(ValueError, match="step fraction"):
        env.step_sized(5, fraction)


def test_a_fractional_step_counts_as_one_motion():
    env = PegInHoleEnv()
    env.reset(seed=1)
    _, _, _, _, full = env.step(5)
    _, _, _, _, half = env.step_sized(5, 0.5)
    assert full["step_fraction"] == 1.0 and half["step_fraction"] == 0.5
    assert half["net_descent"] == 2 and half["motions"] == 2  # counted as the controller counts


def test_learn_from_patterns_alone_matches_learn_with_the_readings_forces():
    env = PegInHoleEnv(profile="paper")
    a1, _ = Nnc(profile="paper").run_episode(env, seed=5, options={"geometry": "square", "offset_mm": [-2.5, -2.5]})
    nnc = Nnc(profile="paper")
    obs, _ = env.reset(seed=5, options={"geometry": "square", "offset_mm": [-2.5, -2.5]})
    a2 = []
    while True:
        a = nnc.act(obs)
        after, _, term, trunc, info = env.step(a)
        a2.append(a)
        if info["outcome"] not in ("error_zone", "cell_fault"):
            nnc.learn(obs, a, after)
        obs = after
        if term or trunc:
            break
    assert a1 == a2


def test_pkb_from_a_file_or_text(repo):
    path = repo / "data" / "pkb.json"
    for pkb in (path, str(path), path.read_text()):
        assert Nnc(pkb=pkb).categories == Nnc().categories


def test_profiles():
    assert blindfold.PROFILES == ("default", "paper")
    for p in blindfold.PROFILES:
        Nnc(profile=p)
        PegInHoleEnv(profile=p)
    with pytest.raises(ValueError, match="profile"):
        Nnc(profile="fastest")


def _comparable(record):
    """An insertion record without what differs between two runs of the same insertion: the clock readings and the
    command line's run information."""
    r = {k: v for k, v in record.items() if k not in ("processing_time_s", "run", "link")}
    r["trace"] = [{k: v for k, v in s.items() if k not in ("processing_time_s", "time_s")} for s in r["trace"]]
    return r


@pytest.mark.parametrize("config, geometry, offset, seed, lifts", [
    # The default controller without revisit avoidance: the limit-cycle detector lifts twice, then stops.
    ("no-revisits", "radiused-square", [1.5, -2.0, 5.0], 1, True),
    ("no-revisits", "circular", [3.0, 3.0, 0.0], 2, True),
    # The default controller: no lift; and a run the workspace limit of the safety decorators ends.
    ("default", "circular", [-0.8, -0.4, 0.0], 1, False),
    ("default", "square", [3.8, 3.8, 8.0], 1, False),
])
def test_nnc_insert_is_the_insertion_loop_of_blindfold_insert(blindfold_cli, repo, tmp_path, config, geometry, offset,
                                                               seed, lifts):
    """``Nnc.insert`` runs the CLI's insertion loop, lift-and-retry recoveries and limit-cycle stop included, and
    writes its record: the same record as ``blindfold insert --json``, step for step."""
    toml = (repo / "configs" / "default.toml").read_text()
    if config == "no-revisits":
        assert "avoid_revisits = true" in toml
        toml = toml.replace("avoid_revisits = true", "avoid_revisits = false")
    path = tmp_path / "controller.toml"
    path.write_text(toml)
    out = tmp_path / "record.json"
    run_cli(blindfold_cli, "insert", "--config", path, "--geometry", geometry, "--offset", ",".join(map(str, offset)),
            "--seed", seed, "--deterministic", "--json", out, check=False)
    cli = json.loads(out.read_text())
    env = PegInHoleEnv(nnc_config=toml)
    nnc = Nnc(config=toml)
    record = nnc.insert(env, seed=seed, options={"geometry": geometry, "offset_mm": offset[:2], "rz_deg": offset[2]})
    assert _comparable(record) == _comparable(cli)
    assert any(s["recovery"] for s in record["trace"]) == lifts
    assert nnc.learned_pairs == record["new_patterns"]
    assert nnc.episode_step_fractions == [s["step_fraction"] for s in record["trace"] if s["motion"] is not None]
    with pytest.raises(ValueError, match="reset"):
        env.step(5)  # the environment's episode is over
    if lifts:
        # The per-step API cannot lift: the same policy stepping the environment runs into the step budget.
        actions, info = Nnc(config=toml).run_episode(env, seed=seed, options={"geometry": geometry,
                                                                             "offset_mm": offset[:2],
                                                                             "rz_deg": offset[2]})
        assert info["outcome"] != "limit_cycle" and [MOTION_NAMES[a] for a in actions] != \
            [s["motion"] for s in record["trace"] if s["motion"] is not None]


def test_nnc_insert_needs_the_environments_configuration():
    with pytest.raises(ValueError, match="configuration is not this policy's"):
        Nnc(profile="paper").insert(PegInHoleEnv(profile="default"), seed=1)
