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


def insert_with_cli(cli, repo, tmp_path, geometry, offset, seed, learning):
    out = tmp_path / f"insert-{geometry}-{seed}-{learning}.json"
    args = ["insert", "--geometry", geometry, "--offset", ",".join(map(str, offset)), "--seed", seed,
            "--learning", learning, "--json", out]
    paper = repo / "configs" / "paper.toml"
    if paper.exists():
        args += ["--config", paper]
    run_cli(cli, *args, check=False)  # exits 1 when the insertion fails; the record is written either way
    return json.loads(out.read_text())


@pytest.mark.parametrize("geometry, offset, seed, learning", [
    ("circular", [-0.8, -0.4, 0.0], 1, "on"),
    ("circular", [-0.8, -0.4, 0.0], 1, "off"),
    ("square", [-2.5, -2.5, 0.0], 5, "on"),
    ("radiused-square", [1.2, -0.7, 3.0], 9, "on"),
])
def test_nnc_policy_makes_the_motions_of_blindfold_insert(blindfold_cli, repo, tmp_path, geometry, offset, seed,
                                                          learning):
    record = insert_with_cli(blindfold_cli, repo, tmp_path, geometry, offset, seed, learning)
    cli_motions = [s["motion"] for s in record["trace"] if s["motion"] is not None]
    cli_forces = [s["force_before"] for s in record["trace"] if s["motion"] is not None]
    env = PegInHoleEnv(profile="paper")
    nnc = Nnc(profile="paper", learning=learning == "on")
    obs, info = env.reset(seed=seed, options={"geometry": geometry, "offset_mm": offset[:2], "rz_deg": offset[2]})
    actions, forces, learned = [], [], 0
    while True:
        a = nnc.act(obs)
        forces.append(info["force_n"])
        obs_after, _, terminated, truncated, info_after = env.step(a)
        actions.append(a)
        if info_after["outcome"] not in ("error_zone", "cell_fault"):
            learned += nnc.learn(obs, a, obs_after, info["force_n"], info_after["force_n"])
        obs, info = obs_after, info_after
        if terminated or truncated:
            break
    assert [MOTION_NAMES[a] for a in actions] == cli_motions
    assert forces == cli_forces  # the same readings, bit for bit
    assert learned == record["new_patterns"]
    assert (info["outcome"] == "inserted") == record["success"]
    # run_episode is the same loop.
    again, final = Nnc(profile="paper", learning=learning == "on").run_episode(
        env, seed=seed, options={"geometry": geometry, "offset_mm": offset[:2], "rz_deg": offset[2]})
    assert [MOTION_NAMES[a] for a in again] == cli_motions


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
