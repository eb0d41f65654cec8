"""One environment step from Python against the same step in Rust.

    python bench/bench_env.py

The motions are those the paper's NNC makes on circular, offset (-0.8, -0.4) mm, seed 1 (chamfer and
bore-wall contact, then the descent). The Python side calls ``PegInHoleEnv.step`` once per motion; the Rust side
runs the same step code in a loop (``blindfold._native.bench_rust_steps``). Resets are not timed.
"""

import time

import blindfold
from blindfold import _native

OPTIONS = {"geometry": "circular", "offset_mm": [-0.8, -0.4], "rz_deg": 0.0}
SEED = 1


def python_steps(env, actions, episodes):
    steps, secs = 0, 0.0
    for _ in range(episodes):
        env.reset(seed=SEED, options=OPTIONS)
        t0 = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            steps += 1
            if terminated or truncated:
                break
        secs += time.perf_counter() - t0
    return steps, secs


def main(episodes=40, rounds=5):
    env = blindfold.PegInHoleEnv(profile="paper")
    actions, info = blindfold.Nnc(profile="paper").run_episode(env, seed=SEED, options=OPTIONS)
    toml = blindfold.profile_config("paper")
    best_py = best_rs = float("inf")
    for _ in range(rounds):  # interleaved, best of each: a shared machine's load hits both alike
        n, s = python_steps(env, actions, episodes)
        best_py = min(best_py, s / n)
        n, s = _native.bench_rust_steps(actions, "circular", -0.8, -0.4, 0.0, SEED, episodes, toml)
        best_rs = min(best_rs, s / n)
    print(f"episode of {len(actions)} motions ({info['outcome']}), {episodes} episodes per round, best of {rounds}")
    print(f"Rust step         {best_rs * 1e6:8.2f} us")
    print(f"Python env.step   {best_py * 1e6:8.2f} us")
    print(f"ratio             {best_py / best_rs:8.2f}x")
    return best_py / best_rs


if __name__ == "__main__":
    main()
