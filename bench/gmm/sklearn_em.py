"""Time scikit-learn's GaussianMixture per EM iteration from fixed initial parameters.

Called by compare_sklearn.sh. `prepare` writes one dataset (raw little-endian f64) and one
set of initial parameters (the GMM model JSON of DESIGN section 6) that both sides read;
`time` fits scikit-learn from exactly those parameters with tol=0 so it runs a fixed number
of iterations, and prints one JSON line.
"""
import json
import sys
import time

import numpy as np


def prepare(data_path, init_path, n, d, k, seed):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-10, 10, size=(k, d))
    labels = rng.integers(0, k, size=n)
    scales = 1.0 + 0.2 * np.arange(d)
    x = centres[labels] + rng.standard_normal((n, d)) * scales
    x.astype("<f8").tofile(data_path)
    # Initial parameters: a perturbed hard assignment (nearest of the true centres + noise).
    init_centres = centres + rng.standard_normal((k, d))
    dist = ((x[:, None, :] - init_centres[None, :, :]) ** 2).sum(-1)
    hard = dist.argmin(1)
    weights, means, covs = [], [], []
    for c in range(k):
        xc = x[hard == c]
        weights.append(len(xc) / n)
        means.append(xc.mean(0))
        covs.append(np.cov(xc.T, bias=True) + 1e-6 * np.eye(d))
    w = np.array(weights)
    w /= w.sum()
    with open(init_path, "w") as f:
        json.dump({"weights": w.tolist(), "means": [m.tolist() for m in means],
                   "covariances": [c.tolist() for c in covs], "log_likelihood": None,
                   "bic": None, "n_iter": 0, "converged": False}, f)


def time_sklearn(data_path, init_path, d, iters):
    import warnings
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.mixture import GaussianMixture

    x = np.fromfile(data_path, dtype="<f8").reshape(-1, d)
    init = json.load(open(init_path))
    precisions = np.array([np.linalg.inv(np.array(c)) for c in init["covariances"]])
    gm = GaussianMixture(n_components=len(init["weights"]), covariance_type="full", tol=0.0,
                         reg_covar=1e-6, max_iter=iters, n_init=1,
                         weights_init=np.array(init["weights"]), means_init=np.array(init["means"]),
                         precisions_init=precisions)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        gm.fit(x[: min(len(x), 1000)])  # warm-up on a slice (imports, caches)
        start = time.perf_counter()
        gm.fit(x)
        seconds = time.perf_counter() - start
    import sklearn
    print(json.dumps({"sklearn_version": sklearn.__version__, "n_iter": int(gm.n_iter_),
                      "fit_seconds": seconds, "seconds_per_iter": seconds / iters,
                      "mean_log_likelihood": float(gm.score(x))}))


def write_csv(data_path, csv_path, d):
    """The dataset as CSV with a header (what `helplab gmm fit` reads), full precision."""
    x = np.fromfile(data_path, dtype="<f8").reshape(-1, d)
    header = ",".join(f"x{j}" for j in range(d))
    np.savetxt(csv_path, x, delimiter=",", header=header, comments="", fmt="%.17g")


def end_to_end(csv_path, k, iters):
    """What `helplab gmm fit DATA --k K --max-iter ITERS --tol 0 --restarts 1` does, the
    scikit-learn way: read the CSV, k-means initialisation, ITERS EM iterations. Timed by the
    caller as a whole process (interpreter start and imports included)."""
    import warnings
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.mixture import GaussianMixture

    x = np.loadtxt(csv_path, delimiter=",", skiprows=1)
    gm = GaussianMixture(n_components=k, covariance_type="full", tol=0.0, reg_covar=1e-6,
                         max_iter=iters, n_init=1, init_params="kmeans", random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        gm.fit(x)
    print(json.dumps({"mean_log_likelihood": float(gm.score(x)), "n_iter": int(gm.n_iter_)}))


if __name__ == "__main__":
    if sys.argv[1] == "csv":
        write_csv(sys.argv[2], sys.argv[3], int(sys.argv[4]))
    elif sys.argv[1] == "end-to-end":
        end_to_end(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))
    elif sys.argv[1] == "prepare":
        prepare(sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6]), int(sys.argv[7]))
    else:
        time_sklearn(sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5]))
