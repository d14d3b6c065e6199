"""``GaussianMixture`` as a scikit-learn estimator.

The fitting is help-lfd's, compiled in ``helplab._core``; this subclass adds what scikit-learn's
tools ask of an estimator beyond ``get_params``/``set_params`` (which the compiled class keeps as
the very objects given, so ``sklearn.base.clone`` accepts them): its tags, so that
``sklearn.pipeline.Pipeline``, ``GridSearchCV`` and ``clone`` treat it as a density estimator.
scikit-learn is imported only when one of its tools asks; ``helplab`` does not need it.
"""

from helplab import _core


class GaussianMixture(_core.GaussianMixture):
    __doc__ = _core.GaussianMixture.__doc__

    def __sklearn_tags__(self):
        from sklearn.utils import Tags, TargetTags

        return Tags(estimator_type="density_estimator", target_tags=TargetTags(required=False))
