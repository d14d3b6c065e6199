"""The Python side of bench/taxi/compare_gymnasium.sh: Gymnasium Taxi-v3 and numpy value iteration.

Reads the Taxi table written by `crates/lab/examples/taxi_speed.rs` (the `helplab export-mdp`
schema) and that example's JSON report, then measures in this run:

- Gymnasium Taxi-v3 steps per second, both through `gym.make("Taxi-v3")` (with its TimeLimit,
  OrderEnforcing and PassiveEnvChecker wrappers) and on `env.unwrapped` (no wrapper overhead),
  with pre-generated random actions and a reset on termination or after 200 steps: the same
  walk the Rust example times;
- numpy value iteration on the identical table for the same fixed number of synchronous sweeps
  (no early stop), in the gather form that fits a deterministic table
  (`V = max_a (R + gamma * (1 - terminal) * V[next])`) and, for reference, the dense form
  (`V = max_a (R + gamma * P V)` with `P` of shape (S*A, S)).

It checks that Gymnasium's own transition table equals ours, that numpy and Rust reach the same
mean start-state value within 1e-6, and prints a table of the numbers and their ratios.
Run it through compare_gymnasium.sh, which pins numpy to one thread before it starts.
"""

import argparse
import json
import os
import sys
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
             "VECLIB_MAXIMUM_THREADS"):
    os.environ.setdefault(_var, "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

TIME_LIMIT = 200  # Taxi-v3's max_episode_steps


def load_table(path):
    """The table as gather arrays (R, next, terminal), dense arrays (R, P) and the start states."""
    with open(path) as f:
        doc = json.load(f)
    n_s, n_a = doc["n_states"], doc["n_actions"]
    reward = np.zeros((n_s, n_a))
    nxt = np.zeros((n_s, n_a), dtype=np.int64)
    terminal = np.zeros((n_s, n_a), dtype=bool)
    dense_r = np.zeros((n_s, n_a))
    dense_p = np.zeros((n_s * n_a, n_s))
    deterministic = True
    for s, a, outcomes in doc["transitions"]:
        if len(outcomes) != 1 or outcomes[0][0] != 1.0:
            deterministic = False
        for p, s2, r, term in outcomes:
            dense_r[s, a] += p * r
            if not term:
                dense_p[s * n_a + a, s2] += p
        p, s2, r, term = outcomes[0]
        reward[s, a], nxt[s, a], terminal[s, a] = r, s2, term
    if not deterministic:
        sys.exit("gym_taxi.py: the table is not deterministic; the gather form only fits Taxi")
    return doc, reward, nxt, terminal, dense_r, dense_p, np.array(doc["start_states"])


def check_against_gymnasium(env, nxt, reward, terminal):
    """Fails unless Gymnasium's Taxi-v3 transition table P equals ours pair for pair."""
    table = env.unwrapped.P
    n_s, n_a = nxt.shape
    if len(table) != n_s:
        sys.exit(f"gym_taxi.py: Gymnasium Taxi-v3 has {len(table)} states, our table {n_s}")
    for s in range(n_s):
        for a in range(n_a):
            (p, s2, r, term), = table[s][a]
            if (p, s2, r, bool(term)) != (1.0, nxt[s, a], reward[s, a], bool(terminal[s, a])):
                sys.exit(f"gym_taxi.py: tables differ at state {s} action {a}: Gymnasium "
                         f"{(p, s2, r, term)}, ours {(1.0, nxt[s, a], reward[s, a], terminal[s, a])}")


def walk(env, actions, steps, seed):
    """Seconds for `steps` random steps, resetting on termination, truncation or 200 steps."""
    env.reset(seed=seed)
    step = env.step
    reset = env.reset
    n = len(actions)
    length = 0
    started = time.perf_counter()
    for i in range(steps):
        _, _, terminated, truncated, _ = step(actions[i % n])
        length += 1
        if terminated or truncated or length == TIME_LIMIT:
            reset()
            length = 0
    return time.perf_counter() - started


def vi_gather(reward, nxt, cont, sweeps):
    """`sweeps` Jacobi sweeps from V = 0 in gather form; `cont = gamma * (1 - terminal)`."""
    v = np.zeros(reward.shape[0])
    for _ in range(sweeps):
        v = (reward + cont * v[nxt]).max(axis=1)
    return v


def vi_dense(dense_r, dense_p, gamma, sweeps):
    """`sweeps` Jacobi sweeps from V = 0 with a dense (S*A, S) transition matrix."""
    n_s, n_a = dense_r.shape
    v = np.zeros(n_s)
    for _ in range(sweeps):
        v = (dense_r + gamma * (dense_p @ v).reshape(n_s, n_a)).max(axis=1)
    return v


def best_of(reps, fn):
    """The shortest of `reps` timings of `fn()`, and its last result."""
    best, result = float("inf"), None
    for _ in range(reps):
        started = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - started)
    return best, result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", required=True, help="the Taxi table JSON written by taxi_speed")
    parser.add_argument("--ours", required=True, help="taxi_speed's JSON report")
    parser.add_argument("--steps", type=int, default=300_000, help="Gymnasium steps per timed walk")
    parser.add_argument("--reps", type=int, default=3, help="repetitions; the best is kept")
    args = parser.parse_args()

    with open(args.ours) as f:
        ours = json.load(f)
    doc, reward, nxt, terminal, dense_r, dense_p, starts = load_table(args.table)
    gamma, sweeps = float(doc["gamma"]), int(ours["vi_sweeps"])

    # Steps per second. Gymnasium >= 1.3 calls the same deterministic Taxi "Taxi-v4".
    env_id = "Taxi-v3" if "Taxi-v3" in gym.registry else "Taxi-v4"
    wrapped = gym.make(env_id)
    unwrapped = gym.make(env_id).unwrapped
    check_against_gymnasium(wrapped, nxt, reward, terminal)
    actions = np.random.default_rng(2024).integers(0, 6, size=1 << 16).tolist()
    t_wrapped = min(walk(wrapped, actions, args.steps, seed) for seed in range(args.reps))
    t_unwrapped = min(walk(unwrapped, actions, args.steps, seed) for seed in range(args.reps))
    gym_wrapped_sps = args.steps / t_wrapped
    gym_unwrapped_sps = args.steps / t_unwrapped

    # Value iteration, same table, same number of sweeps.
    cont = gamma * (1.0 - terminal)
    t_gather, v_gather = best_of(args.reps, lambda: vi_gather(reward, nxt, cont, sweeps))
    dense_sweeps = min(sweeps, 200)  # the dense form is slow; its per-sweep time is what counts
    t_dense, _ = best_of(max(1, args.reps // 2), lambda: vi_dense(dense_r, dense_p, gamma, dense_sweeps))
    v_dense = vi_dense(dense_r, dense_p, gamma, sweeps)
    np_start_mean = float(v_gather[starts].mean())
    dense_start_mean = float(v_dense[starts].mean())
    diff = max(abs(np_start_mean - ours["v_start_mean"]), abs(dense_start_mean - ours["v_start_mean"]))
    if diff > 1e-6:
        sys.exit(f"gym_taxi.py: mean start-state values differ by {diff:.3e} "
                 f"(Rust {ours['v_start_mean']!r}, numpy gather {np_start_mean!r}, dense {dense_start_mean!r})")

    ours_sps = ours["steps_per_second"]
    ours_sweep = ours["vi_seconds_per_sweep"]
    np_sweep = t_gather / sweeps
    dense_sweep = t_dense / dense_sweeps
    print(f"gymnasium {gym.__version__}, numpy {np.__version__}, python {sys.version.split()[0]}; "
          f"one thread each; best of {args.reps}")
    print(f"Gymnasium {env_id}'s transition table equals ours ({nxt.shape[0]} states x {nxt.shape[1]} actions)")
    print(f"mean start-state value after {sweeps} sweeps, gamma {gamma}: Rust {ours['v_start_mean']:.12f}, "
          f"numpy {np_start_mean:.12f} (|diff| {diff:.1e} <= 1e-6)")
    print()
    print(f"{'measure':<38}{'ours (Rust)':>14}{'theirs':>14}{'ratio ours/theirs':>20}")
    rows = [
        (f"steps/s vs gym.make('{env_id}')", ours_sps, gym_wrapped_sps, ours_sps / gym_wrapped_sps),
        (f"steps/s vs {env_id} .unwrapped", ours_sps, gym_unwrapped_sps, ours_sps / gym_unwrapped_sps),
    ]
    for name, a, b, r in rows:
        print(f"{name:<38}{a:>14.4g}{b:>14.4g}{r:>19.1f}x")
    rows = [
        ("VI s/sweep vs numpy gather", ours_sweep, np_sweep, ours_sweep / np_sweep),
        ("VI s/sweep vs numpy dense P@V", ours_sweep, dense_sweep, ours_sweep / dense_sweep),
    ]
    for name, a, b, r in rows:
        print(f"{name:<38}{a:>14.4g}{b:>14.4g}{r:>20.4f} (numpy {1 / r:.1f}x slower)")
    print()
    print(f"Rust steps: {ours['steps']:,} per walk; Gymnasium steps: {args.steps:,} per walk; "
          f"VI sweeps: {sweeps} (dense numpy: {dense_sweeps} timed)")
    print(f"Rust help_mdp::value_iteration to 1e-10: {ours['library_vi_sweeps']} sweeps, "
          f"{ours['library_vi_seconds_per_sweep']:.3g} s/sweep; "
          f"a plain loop over the outcome slices (same values, bit for bit): "
          f"{ours['vi_outcome_slices_seconds_per_sweep']:.3g} s/sweep")


if __name__ == "__main__":
    main()
