"""``GaussianMixture`` as a scikit-learn estimator.

The fitting is help-lfd's, compiled in ``helplab._core``; this subclass adds what scikit-learn's
tools ask of an estimator beyond ``get_params``/``set_params`` (which the compiled class keeps as
the very objects given, so ``sklearn.base.clone`` accepts them):

* its tags, so that ``Pipeline``, ``GridSearchCV`` and ``clone`` treat it as a density estimator;
* its inputs checked by scikit-learn's own ``validate_data`` (scikit-learn's messages for 1-D,
  empty, sparse, complex or non-finite input and for a wrong number of features; ``n_features_in_``,
  and ``feature_names_in_`` after fitting a DataFrame), and ``NotFittedError`` before ``fit``.

scikit-learn is imported only when it is installed; without it the compiled class checks the
inputs itself (with its own words) and ``n_features_in_`` is still set.
"""

import numpy as np

from helplab import _core

try:
    from sklearn.utils.validation import check_is_fitted, validate_data
except ImportError:  # scikit-learn is optional
    check_is_fitted = validate_data = None


class GaussianMixture(_core.GaussianMixture):
    __doc__ = _core.GaussianMixture.__doc__

    def __sklearn_tags__(self):
        from sklearn.utils import Tags, TargetTags

        return Tags(estimator_type="density_estimator", target_tags=TargetTags(required=False))

    def _check(self, X, reset):
        """X as float64, checked as scikit-learn checks it (at fit, `reset` records its width
        and feature names; later calls compare with them)."""
        if not reset:
            self._check_fitted()
        if validate_data is not None:
            return validate_data(self, X, reset=reset, dtype=np.float64, ensure_min_samples=2 if reset else 1)
        X = np.asarray(X, dtype=np.float64)
        if reset and X.ndim == 2:
            self.n_features_in_ = X.shape[1]
        return X

    def _check_fitted(self):
        if check_is_fitted is not None:
            check_is_fitted(self)

    def fit(self, X, y=None):
        return super().fit(self._check(X, reset=True))

    def fit_predict(self, X, y=None):
        return super().fit_predict(self._check(X, reset=True))

    def predict(self, X):
        return super().predict(self._check(X, reset=False))

    def predict_proba(self, X):
        return super().predict_proba(self._check(X, reset=False))

    def score_samples(self, X):
        return super().score_samples(self._check(X, reset=False))

    def score(self, X, y=None):
        return super().score(self._check(X, reset=False))

    def bic(self, X):
        return super().bic(self._check(X, reset=False))

    def aic(self, X):
        return super().aic(self._check(X, reset=False))

    def sample(self, n_samples=1):
        self._check_fitted()
        return super().sample(n_samples)
