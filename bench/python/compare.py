"""helplab against Gymnasium and scikit-learn, measured in one run; see compare.sh.

Prints per-operation times and the ratios the issue sets goals for. Times are the best of a few
repeats (the least disturbed by other load on the machine)."""

import argparse
import os
import subprocess
import tempfile
import time
import warnings

import gymnasium as gym
import numpy as np

import helplab


def best_of(repeats, fn):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def step_loop(env, actions):
    def run():
        env.reset(seed=0)
        step = env.step
        for a in actions:
            _, _, terminated, truncated, _ = step(a)
            if terminated or truncated:
                env.reset()

    return run


def taxi(n_steps, num_envs, vector_steps):
    actions = [int(a) for a in np.random.default_rng(0).integers(0, 6, size=n_steps)]
    gym_id = "Taxi-v4" if "Taxi-v4" in gym.registry else "Taxi-v3"
    rows = []
    for label, make in [
        ("gym.make (wrappers)", gym.make),
        ("unwrapped", lambda i: gym.make(i).unwrapped),
    ]:
        theirs = best_of(3, step_loop(make(gym_id), actions)) / n_steps
        ours = best_of(3, step_loop(make("helplab/Taxi-v4"), actions)) / n_steps
        rows.append((label, theirs, ours))
    print(f"Taxi step from Python ({n_steps:,} steps, best of 3), Gymnasium {gym.__version__} {gym_id}:")
    for label, theirs, ours in rows:
        print(f"  {label:<22} Gymnasium {theirs * 1e6:7.3f} us   helplab {ours * 1e6:7.3f} us   speed-up {theirs / ours:6.2f}x")

    venv = gym.make_vec("helplab/Taxi-v4", num_envs=num_envs, vectorization_mode="vector_entry_point")
    batch = np.random.default_rng(1).integers(0, 6, size=(vector_steps, num_envs))

    def vector_run():
        venv.reset(seed=0)
        for a in batch:
            venv.step(a)

    per_env_step = best_of(3, vector_run) / (vector_steps * num_envs)
    sync = gym.make_vec(gym_id, num_envs=num_envs, vectorization_mode="sync")
    sync_batch = batch[: max(1, vector_steps // 20)]

    def sync_run():
        sync.reset(seed=0)
        for a in sync_batch:
            sync.step(a)

    sync_per_env_step = best_of(3, sync_run) / (len(sync_batch) * num_envs)
    single = rows[0][1]
    print(f"  vectorised, {num_envs} copies    helplab {per_env_step * 1e9:7.1f} ns per copy-step: "
          f"{single / per_env_step:7.1f}x Gymnasium's step, "
          f"{sync_per_env_step / per_env_step:7.1f}x Gymnasium's SyncVectorEnv ({sync_per_env_step * 1e6:.3f} us per copy-step)")


def gmm(n, d, k, cli, repeats):
    from sklearn import __version__ as sklearn_version
    from sklearn.mixture import GaussianMixture as SkGaussianMixture

    rng = np.random.default_rng(0)
    centres = rng.normal(scale=2.5, size=(k, d))
    labels = rng.integers(0, k, size=n)
    x = centres[labels] + rng.normal(size=(n, d)) * rng.uniform(0.5, 1.5, size=(k, d))[labels]
    print(f"\nGMM fit, N = {n:,}, D = {d}, K = {k}, full covariances (scikit-learn {sklearn_version}):")
    try:
        from threadpoolctl import threadpool_info

        for pool in threadpool_info():
            print(f"  scikit-learn's BLAS: {pool.get('internal_api')} {pool.get('version')}, "
                  f"{pool.get('num_threads')} threads, {pool.get('architecture')} kernels")
    except ImportError:
        pass

    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - scikit-learn depends on threadpoolctl
        threadpool_limits = None

    def sklearn_fit(threads, **params):
        def run():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                estimator = SkGaussianMixture(k, covariance_type="full", **params)
                if threadpool_limits is None or threads is None:
                    return estimator.fit(x)
                with threadpool_limits(threads):
                    return estimator.fit(x)

        return run

    # The same EM first: both from the same initial parameters (a helplab fit's), exactly 20
    # iterations (tol = 0). scikit-learn runs once with its default BLAS threads and once with
    # one thread; the faster setting counts here and for the default fit below (on a loaded
    # machine its threads can slow it down several times).
    model = helplab.GaussianMixture(k, random_state=0).fit(x)
    init = dict(weights_init=model.weights_, means_init=model.means_, precisions_init=model.precisions_, tol=0.0)

    def ours_em():
        # Exactly 20 iterations with tol = 0 never converges: its ConvergenceWarning is expected.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return helplab.GaussianMixture(k, max_iter=20, **init).fit(x)

    e_ours = best_of(repeats, ours_em)
    e_default = best_of(1, sklearn_fit(None, max_iter=20, **init))
    e_one = best_of(1, sklearn_fit(1, max_iter=20, **init))
    threads = 1 if e_one <= e_default else None
    e_theirs = min(e_one, e_default)
    print(f"  20 EM iterations       scikit-learn {e_theirs:7.3f} s (default threads {e_default:.3f} s, 1 thread {e_one:.3f} s)")
    print(f"                         helplab      {e_ours:7.3f} s   speed-up {e_theirs / e_ours:5.2f}x"
          f"   (mean log-likelihoods {sklearn_fit(threads, max_iter=20, **init)().score(x):.9f} / {ours_em().score(x):.9f})")

    # Default fits: each library's own k-means start, tol 1e-3, at most 100 iterations.
    def ours_default():
        return helplab.GaussianMixture(k, random_state=0).fit(x)

    t_ours = best_of(repeats, ours_default)
    start = time.perf_counter()
    sk_model = sklearn_fit(threads, random_state=0)()
    t_theirs = time.perf_counter() - start
    label = "1 thread" if threads == 1 else "default threads"
    print(f"  default fit            scikit-learn {t_theirs:7.3f} s ({sk_model.n_iter_} iterations, {label})")
    print(f"                         helplab      {t_ours:7.3f} s ({model.n_iter_} iterations)   speed-up {t_theirs / t_ours:5.2f}x")
    print(f"                         mean log-likelihood: scikit-learn {sk_model.score(x):.6f}, helplab {model.score(x):.6f}")
    print(f"                         per iteration: speed-up {(t_theirs / sk_model.n_iter_) / (t_ours / model.n_iter_):5.2f}x")

    # The Python call against the command line: the same data, seed and settings.
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "x.csv")
        np.savetxt(path, x, delimiter=",", header=",".join(f"x{i}" for i in range(d)), comments="", fmt="%.17g")
        args = [cli, "gmm", "fit", path, "--k", str(k), "--seed", "0", "--restarts", "1", "--max-iter", "100",
                "--tol", "1e-3", "--reg-covar", "1e-6", "--out", os.path.join(tmp, "m.json")]
        t_cli = best_of(repeats, lambda: subprocess.run(args, check=True, capture_output=True))
        t_py = best_of(repeats, lambda: helplab.GaussianMixture(k, random_state=0).fit(x))
        t_read = best_of(repeats, lambda: np.loadtxt(path, delimiter=",", skiprows=1))
    print(f"  Python call vs CLI     helplab gmm fit {t_cli:7.3f} s (reads the CSV itself)   "
          f"GaussianMixture.fit {t_py:7.3f} s   ratio {t_py / t_cli:5.3f} "
          f"({(t_py / t_cli - 1) * 100:+.1f}%; np.loadtxt of the same CSV alone: {t_read:.3f} s)")


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--helplab", required=True, help="the helplab binary")
    parser.add_argument("--steps", type=int, default=200_000)
    parser.add_argument("--num-envs", type=int, default=1024)
    parser.add_argument("--vector-steps", type=int, default=2_000)
    parser.add_argument("--n", type=int, default=200_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"helplab {helplab.__version__}, numpy {np.__version__}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f} at the start")
    taxi(args.steps, args.num_envs, args.vector_steps)
    gmm(args.n, 4, 8, args.helplab, args.repeats)
    print(f"\nload average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
