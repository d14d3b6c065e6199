"""GaussianMixture is a scikit-learn estimator: every check of `parametrize_with_checks` passes,
and the parameters scikit-learn users reach for (random_state as a RandomState or Generator,
means_init alone, warm_start, verbose, every init_params, a DataFrame's feature names, a
ConvergenceWarning) behave as in scikit-learn. Signatures show the real defaults."""

import inspect
import warnings

import numpy as np
import pandas as pd
import pytest
from sklearn.exceptions import ConvergenceWarning, NotFittedError
from sklearn.utils.estimator_checks import parametrize_with_checks

import helplab

rng = np.random.default_rng(1)
X = np.vstack([rng.normal(0, 1, (300, 2)), rng.normal(6, 1, (300, 2))])


@parametrize_with_checks([helplab.GaussianMixture(covariance_type=t) for t in ["full", "tied", "diag", "spherical"]])
def test_scikit_learn_estimator_checks(estimator, check):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        check(estimator)


def test_signatures_show_the_real_defaults():
    params = inspect.signature(helplab.GaussianMixture).parameters
    defaults = {name: p.default for name, p in params.items()}
    assert defaults == helplab.GaussianMixture().get_params()
    assert defaults["tol"] == 1e-3 and defaults["covariance_type"] == "full" and defaults["warm_start"] is False
    assert inspect.signature(helplab.MBPAgent).parameters["default_reward"].default == -1.0
    assert inspect.signature(helplab.Instructor).parameters["punishment"].default == -1.0
    for cls in [helplab.GaussianMixture, helplab.MBPAgent, helplab.Instructor, helplab.QLearning]:
        assert all(p.default is not Ellipsis for p in inspect.signature(cls).parameters.values()), cls


def test_not_fitted_and_wrong_inputs_raise_scikit_learns_errors():
    gm = helplab.GaussianMixture(2)
    with pytest.raises(NotFittedError):
        gm.predict(X)
    with pytest.raises(NotFittedError):
        gm.sample(3)
    gm.fit(X)
    with pytest.raises(ValueError, match="X has 3 features, but GaussianMixture is expecting 2 features"):
        gm.predict(np.ones((4, 3)))
    with pytest.raises(ValueError, match="Expected 2D array, got 1D array"):
        gm.predict(X[:, 0])
    with pytest.raises(ValueError, match="Complex data not supported"):
        gm.fit(X + 1j)


def test_random_state_takes_an_int_a_random_state_or_a_generator():
    by_int = [helplab.GaussianMixture(2, random_state=5).fit(X).means_ for _ in range(2)]
    np.testing.assert_array_equal(*by_int)
    by_state = [helplab.GaussianMixture(2, random_state=np.random.RandomState(3)).fit(X).means_ for _ in range(2)]
    np.testing.assert_array_equal(*by_state)
    gen = helplab.GaussianMixture(2, random_state=np.random.default_rng(3)).fit(X)
    assert gen.converged_
    # A shared generator moves on: two samples from it differ.
    gm = helplab.GaussianMixture(2, random_state=np.random.default_rng(0)).fit(X)
    assert not np.array_equal(gm.sample(5)[0], gm.sample(5)[0])


def test_means_init_alone_starts_from_those_means():
    means = np.array([[6.0, 6.0], [0.0, 0.0]])
    gm = helplab.GaussianMixture(2, means_init=means, random_state=0).fit(X)
    # The components keep the order of the means given.
    np.testing.assert_allclose(gm.means_, means, atol=0.3)
    with pytest.raises(ValueError, match="means_init has shape"):
        helplab.GaussianMixture(3, means_init=means).fit(X)


def test_a_convergence_warning_when_em_stops_at_max_iter():
    with pytest.warns(ConvergenceWarning, match="did not converge"):
        helplab.GaussianMixture(2, max_iter=1, tol=1e-12, random_state=0).fit(X)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        helplab.GaussianMixture(2, random_state=0).fit(X)


def test_feature_names_in_after_fitting_a_dataframe():
    frame = pd.DataFrame(X, columns=["width", "height"])
    gm = helplab.GaussianMixture(2, random_state=0).fit(frame)
    assert list(gm.feature_names_in_) == ["width", "height"]
    assert gm.n_features_in_ == 2
    np.testing.assert_array_equal(gm.predict(frame), gm.predict(X))


def test_warm_start_continues_from_the_last_fit():
    cold = helplab.GaussianMixture(2, max_iter=1, random_state=0)
    warm = helplab.GaussianMixture(2, max_iter=1, random_state=0, warm_start=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        bounds_cold = [cold.fit(X).lower_bound_ for _ in range(4)]
        bounds_warm = [warm.fit(X).lower_bound_ for _ in range(4)]
    assert len(set(bounds_cold)) == 1
    assert bounds_warm[0] == bounds_cold[0]
    assert all(b >= a - 1e-12 for a, b in zip(bounds_warm, bounds_warm[1:])) and bounds_warm[-1] > bounds_warm[0]


def test_verbose_prints_how_the_fit_ended(capsys):
    helplab.GaussianMixture(2, random_state=0, verbose=2).fit(X)
    out = capsys.readouterr().out
    assert out.startswith("Initialization converged.") and "lower bound" in out


@pytest.mark.parametrize("init", ["kmeans", "k-means++", "random", "random_from_data"])
def test_every_init_params_is_taken(init):
    gm = helplab.GaussianMixture(2, init_params=init, random_state=0, n_init=2).fit(X)
    found = np.sort(gm.means_[:, 0])
    if init == "random":
        # A random component per sample starts both at the overall mean; EM stays near it
        # (so does scikit-learn's, from its random responsibilities, on these blobs).
        np.testing.assert_allclose(found, [3, 3], atol=0.3)
    else:
        np.testing.assert_allclose(found, [0, 6], atol=0.3)
    with pytest.raises(ValueError, match="init_params"):
        helplab.GaussianMixture(2, init_params="nope").fit(X)
