"""GaussianMixture, GMR and TaskModel: the same model as `helplab gmm fit`, scikit-learn's
log-likelihood from the same start, scikit-learn's API names, and the command line's refusals."""

import json
import pickle
import warnings

import numpy as np
import pytest

import helplab


def blobs(n=600, seed=0):
    rng = np.random.default_rng(seed)
    centres = np.array([[0.0, 0.0, 0.0], [5.0, 5.0, 0.0], [0.0, 6.0, 3.0]])
    labels = rng.integers(0, 3, size=n)
    return centres[labels] + rng.normal(size=(n, 3)) * np.array([1.0, 0.5, 0.8])


def write_csv(path, x):
    header = ",".join(f"x{i}" for i in range(x.shape[1]))
    np.savetxt(path, x, delimiter=",", header=header, comments="", fmt="%.17g")


def test_a_fit_from_python_equals_helplab_gmm_fit(helplab_cli, tmp_path):
    x = blobs()
    write_csv(tmp_path / "x.csv", x)
    cli = json.loads(helplab_cli(
        "gmm", "fit", tmp_path / "x.csv", "--k", 3, "--seed", 11, "--restarts", 2, "--max-iter", 150,
        "--tol", 1e-5, "--reg-covar", 1e-6, "--json",
    ).stdout)
    gm = helplab.GaussianMixture(3, tol=1e-5, reg_covar=1e-6, max_iter=150, n_init=2, random_state=11).fit(x)
    np.testing.assert_array_equal(gm.weights_, np.array(cli["weights"]))
    np.testing.assert_array_equal(gm.means_, np.array(cli["means"]))
    np.testing.assert_array_equal(gm.covariances_, np.array(cli["covariances"]))
    assert gm.n_iter_ == cli["n_iter"] and gm.converged_ == cli["converged"]
    assert gm.lower_bound_ == cli["log_likelihood"]
    assert gm.bic(x) == pytest.approx(cli["bic"], rel=1e-12)
    assert json.loads(gm.to_json()) == cli


def initial_precisions(covariance_type, k, d):
    """Precisions of scikit-learn's shape for the type, different per component."""
    scale = 1.0 + 0.2 * np.arange(k)
    return {
        "full": np.stack([np.eye(d) * s for s in scale]),
        "tied": np.eye(d) * 1.3 + 0.1,
        "diag": np.outer(scale, np.linspace(0.8, 1.2, d)),
        "spherical": scale,
    }[covariance_type]


COVARIANCE_SHAPES = {"full": (4, 3, 3), "tied": (3, 3), "diag": (4, 3), "spherical": (4,)}


@pytest.mark.parametrize("covariance_type", ["full", "tied", "diag", "spherical"])
def test_em_matches_scikit_learn_from_the_same_initial_parameters(covariance_type):
    sklearn_mixture = pytest.importorskip("sklearn.mixture")
    x = blobs(n=2000, seed=4)
    rng = np.random.default_rng(1)
    k, d = 4, x.shape[1]
    weights = np.full(k, 1.0 / k)
    means = x[rng.choice(len(x), size=k, replace=False)]
    precisions = initial_precisions(covariance_type, k, d)
    common = dict(weights_init=weights, means_init=means, precisions_init=precisions, tol=0.0, reg_covar=1e-6,
                  covariance_type=covariance_type)
    for iterations in [1, 5, 40]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ours = helplab.GaussianMixture(k, max_iter=iterations, **common).fit(x)
            theirs = sklearn_mixture.GaussianMixture(k, max_iter=iterations, **common).fit(x)
        assert ours.n_iter_ == theirs.n_iter_ == iterations
        assert ours.score(x) == pytest.approx(theirs.score(x), rel=1e-9, abs=1e-9)
        np.testing.assert_allclose(ours.score_samples(x), theirs.score_samples(x), rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(ours.weights_, theirs.weights_, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(ours.means_, theirs.means_, rtol=1e-8, atol=1e-8)
        for name in ["covariances_", "precisions_", "precisions_cholesky_"]:
            assert getattr(ours, name).shape == getattr(theirs, name).shape == COVARIANCE_SHAPES[covariance_type]
            np.testing.assert_allclose(getattr(ours, name), getattr(theirs, name), rtol=1e-7, atol=1e-9, err_msg=name)
        np.testing.assert_allclose(ours.predict_proba(x), theirs.predict_proba(x), atol=1e-8)
        np.testing.assert_array_equal(ours.predict(x), theirs.predict(x))
        assert ours.bic(x) == pytest.approx(theirs.bic(x), rel=1e-9)
        assert ours.aic(x) == pytest.approx(theirs.aic(x), rel=1e-9)
        # BIC's penalty counts scikit-learn's _n_parameters of the type.
        penalty = (ours.bic(x) + 2 * ours.score(x) * len(x)) / np.log(len(x))
        assert penalty == pytest.approx(theirs._n_parameters(), rel=1e-9)


@pytest.mark.parametrize("covariance_type", ["tied", "diag", "spherical"])
def test_a_covariance_type_from_python_equals_helplab_gmm_fit(helplab_cli, tmp_path, covariance_type):
    # The same fit from `helplab gmm fit --covariance-type TYPE` and from Python, bit for bit;
    # the JSON holds K full matrices with the type's structure and names the type.
    x = blobs()
    write_csv(tmp_path / "x.csv", x)
    cli = json.loads(helplab_cli(
        "gmm", "fit", tmp_path / "x.csv", "--k", 3, "--seed", 11, "--restarts", 2, "--max-iter", 150,
        "--tol", 1e-5, "--covariance-type", covariance_type, "--json",
    ).stdout)
    assert cli["covariance_type"] == covariance_type
    gm = helplab.GaussianMixture(3, tol=1e-5, max_iter=150, n_init=2, random_state=11,
                                 covariance_type=covariance_type).fit(x)
    full = np.array(cli["covariances"])
    compact = {"tied": full[0], "diag": np.diagonal(full, axis1=1, axis2=2), "spherical": full[:, 0, 0]}
    np.testing.assert_array_equal(gm.covariances_, compact[covariance_type])
    np.testing.assert_array_equal(gm.weights_, np.array(cli["weights"]))
    np.testing.assert_array_equal(gm.means_, np.array(cli["means"]))
    assert gm.lower_bound_ == cli["log_likelihood"] and gm.n_iter_ == cli["n_iter"]
    assert gm.bic(x) == pytest.approx(cli["bic"], rel=1e-12)
    assert json.loads(gm.to_json()) == cli


def test_an_unknown_covariance_type_is_refused_with_the_command_lines_words(helplab_cli, tmp_path):
    x = blobs(n=100)
    write_csv(tmp_path / "x.csv", x)
    cli = helplab_cli("gmm", "fit", tmp_path / "x.csv", "--k", 2, "--covariance-type", "diagonal", check=False)
    assert cli.returncode == 2
    with pytest.raises(ValueError) as error:
        helplab.GaussianMixture(2, covariance_type="diagonal").fit(x)
    assert "use full, tied, diag or spherical" in str(error.value)
    assert str(error.value) in cli.stderr, (str(error.value), cli.stderr)


@pytest.mark.parametrize("covariance_type", ["tied", "diag", "spherical"])
def test_gmr_of_a_restricted_mixture_conditions_its_full_covariances(covariance_type):
    # GMR converts the type's covariances to full ones: the conditional mean written out in
    # numpy from covariances expanded by hand.
    rng = np.random.default_rng(5)
    t = rng.uniform(0, 1, size=800)
    x = np.column_stack([t, 2 * t + rng.normal(scale=0.1, size=800), np.sin(3 * t)])
    gm = helplab.GaussianMixture(4, covariance_type=covariance_type, random_state=0).fit(x)
    k, d = 4, 3
    c = gm.covariances_
    if covariance_type == "tied":
        full = np.broadcast_to(c, (k, d, d))
    elif covariance_type == "diag":
        full = np.stack([np.diag(v) for v in c])
    else:
        full = np.stack([np.eye(d) * v for v in c])
    queries = np.array([[0.1], [0.5], [0.9]])
    means, covariances = helplab.GMR(gm).predict(queries, in_dims=[0])
    for q, mean in zip(queries[:, 0], means):
        s_ii = full[:, 0, 0]
        h = gm.weights_ * np.exp(-0.5 * (q - gm.means_[:, 0]) ** 2 / s_ii) / np.sqrt(2 * np.pi * s_ii)
        h /= h.sum()
        gains = full[:, 1:, 0] / s_ii[:, None]
        conditional = gm.means_[:, 1:] + gains * (q - gm.means_[:, :1])
        np.testing.assert_allclose(mean, h @ conditional, rtol=1e-9, atol=1e-12)
    assert covariances.shape == (3, 2, 2) and np.all(np.linalg.eigvalsh(covariances) > 0)
    # A pickled (JSON) copy keeps the type and every value.
    again = pickle.loads(pickle.dumps(gm))
    assert again.covariance_type == covariance_type
    np.testing.assert_array_equal(again.covariances_, gm.covariances_)
    np.testing.assert_array_equal(again.score_samples(x), gm.score_samples(x))


def test_scikit_learn_names_and_shapes():
    x = blobs(n=300)
    gm = helplab.GaussianMixture(n_components=3, random_state=0)
    with pytest.raises(AttributeError, match="not fitted"):
        gm.means_
    assert gm.fit(x) is gm
    assert gm.weights_.shape == (3,) and gm.means_.shape == (3, 3) and gm.covariances_.shape == (3, 3, 3)
    np.testing.assert_allclose(gm.precisions_ @ gm.covariances_, np.broadcast_to(np.eye(3), (3, 3, 3)), atol=1e-9)
    assert gm.predict_proba(x).shape == (300, 3) and gm.predict(x).dtype == np.int64
    assert gm.score_samples(x).shape == (300,) and np.isfinite(gm.score(x))
    samples, labels = gm.sample(500)
    assert samples.shape == (500, 3) and labels.shape == (500,)
    assert np.all(np.diff(labels) >= 0), "grouped by component, as scikit-learn does"
    assert gm.get_params()["n_components"] == 3
    assert gm.set_params(max_iter=7).max_iter == 7
    with pytest.raises(ValueError, match="no parameter"):
        gm.set_params(colour="blue")
    copy = helplab.GaussianMixture(**gm.get_params())
    assert copy.get_params() == gm.get_params()
    sklearn_mixture = pytest.importorskip("sklearn.mixture")
    # scikit-learn's style: the parameters that differ from the defaults, sorted by name.
    assert repr(gm) == repr(sklearn_mixture.GaussianMixture(n_components=3, max_iter=7, random_state=0))
    assert repr(helplab.GaussianMixture()) == "GaussianMixture()"
    labels = helplab.GaussianMixture(3, random_state=0).fit_predict(x)
    np.testing.assert_array_equal(labels, gm.predict(x))
    # Lists and Fortran-ordered arrays are accepted as well.
    assert gm.score(x.tolist()) == pytest.approx(gm.score(np.asfortranarray(x)))


@pytest.mark.parametrize("flag, value, python", [
    ("--reg-covar", -1, dict(reg_covar=-1.0)),
    ("--tol", -1, dict(tol=-1.0)),
    ("--max-iter", 0, dict(max_iter=0)),
    ("--restarts", 0, dict(n_init=0)),
    ("--k", 5000, dict(n_components=5000)),
])
def test_bad_arguments_raise_value_error_with_the_command_lines_words(helplab_cli, tmp_path, flag, value, python):
    x = blobs(n=100)
    write_csv(tmp_path / "x.csv", x)
    args = {"--k": 2, "--reg-covar": 1e-6, "--tol": 1e-3, "--max-iter": 100, "--restarts": 1}
    args[flag] = value
    flat = [f"{flag}={value}" for flag, value in args.items()]
    cli = helplab_cli("gmm", "fit", tmp_path / "x.csv", *flat, check=False)
    assert cli.returncode != 0
    params = dict(n_components=2, **{k: v for k, v in python.items() if k != "n_components"})
    if "n_components" in python:
        params["n_components"] = python["n_components"]
    with pytest.raises(ValueError) as error:
        helplab.GaussianMixture(**params).fit(x)
    assert str(error.value) in cli.stderr, (str(error.value), cli.stderr)


def test_unknown_domain_words_match_the_command_line(helplab_cli):
    cli = helplab_cli("solve", "nope", check=False)
    with pytest.raises(ValueError) as error:
        helplab.Domain("nope")
    assert cli.returncode != 0 and str(error.value) in cli.stderr


def test_gmr_conditions_on_the_inputs(helplab_cli, tmp_path):
    rng = np.random.default_rng(2)
    t = rng.uniform(0, 1, size=1500)
    y = np.stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)], axis=1) + rng.normal(scale=0.05, size=(1500, 2))
    x = np.column_stack([t, y])
    gm = helplab.GaussianMixture(8, random_state=3, max_iter=200).fit(x)
    queries = np.array([[0.1], [0.4], [0.8]])
    means, covariances = helplab.GMR(gm).predict(queries, in_dims=[0])
    assert means.shape == (3, 2) and covariances.shape == (3, 2, 2)
    truth = np.stack([np.sin(2 * np.pi * queries[:, 0]), np.cos(2 * np.pi * queries[:, 0])], axis=1)
    np.testing.assert_allclose(means, truth, atol=0.15)
    # The same answers as `helplab gmr` on the same model.
    (tmp_path / "model.json").write_text(gm.to_json())
    cli = json.loads(helplab_cli("gmr", tmp_path / "model.json", "--in", "0", "--at", "0.1;0.4;0.8", "--json").stdout)
    answers = cli["models"][0]["queries"]
    np.testing.assert_allclose(means, np.array([q["mean"] for q in answers]), rtol=1e-12, atol=1e-12)
    moment = np.array([q["covariance_moment_matched"] for q in answers]).reshape(3, 2, 2)
    np.testing.assert_allclose(covariances, moment, rtol=1e-12, atol=1e-12)
    _, sum_h2 = helplab.GMR(gm).predict(queries, in_dims=[0], covariance="sum_h2")
    np.testing.assert_allclose(sum_h2, np.array([q["covariance_sum_h2"] for q in answers]).reshape(3, 2, 2), atol=1e-12)
    with pytest.raises(ValueError):
        helplab.GMR(gm).predict(queries, in_dims=[7])


def reaching_demonstrations():
    """Three demonstrations in 2-D reaching an object "goal" from different starts, as CSV."""
    rows = ["demo,t,x,y,goal_x,goal_y"]
    for demo, (sx, sy, gx, gy) in enumerate([(0, 0, 10, 5), (1, -1, 9, 6), (-1, 1, 11, 4)]):
        for i in range(40):
            s = i / 39
            rows.append(f"d{demo},{s},{sx + (gx - sx) * s},{sy + (gy - sy) * s},{gx},{gy}")
    return "\n".join(rows) + "\n"


def test_task_model_learns_and_reproduces():
    # Two demonstrations in 2-D reaching an object "goal" from different starts.
    text = reaching_demonstrations()
    try:
        model = helplab.TaskModel.learn(text, components=2, alignment="resample")
    except ValueError as e:
        pytest.fail(f"the demonstrations were refused: {e}")
    assert model.objects == ["goal"] and model.dims == 2
    run = model.reproduce([("goal", [12.0, 8.0])])
    end = run["positions"][-1]
    assert np.linalg.norm(end - np.array([12.0, 8.0])) < 1.0
    again = helplab.TaskModel.from_json(model.to_json())
    assert again.objects == model.objects
    with pytest.raises(ValueError):
        helplab.TaskModel.learn(text, alignment="sideways")


def test_the_joint_tp_gmm_is_learned_from_python_and_matches_the_command_line(tmp_path, helplab_cli):
    # model="tp-gmm" gives pbdlib's joint mixture, stated in its JSON, and the same model as
    # `helplab lfd learn --model tp-gmm` on the same file; key points are refused for it.
    text = reaching_demonstrations()
    joint = helplab.TaskModel.learn(text, components=2, alignment="resample", model="tp-gmm")
    record = json.loads(joint.to_json())
    assert record["model"] == "tp-gmm"
    per_frame = json.loads(helplab.TaskModel.learn(text, components=2, alignment="resample").to_json())
    assert per_frame["model"] == "per-frame"
    (tmp_path / "demos.csv").write_text(text)
    helplab_cli("lfd", "learn", tmp_path / "demos.csv", "--components", "2", "--alignment", "resample",
                "--model", "tp-gmm", "--out", tmp_path / "cli.json")
    assert json.loads((tmp_path / "cli.json").read_text()) == record
    end = joint.reproduce([("goal", [12.0, 8.0])])["positions"][-1]
    assert np.linalg.norm(end - np.array([12.0, 8.0])) < 1.0
    with pytest.raises(ValueError, match="key points"):
        helplab.TaskModel.learn(text, components=2, model="tp-gmm", key_points=True)
    with pytest.raises(ValueError):
        helplab.TaskModel.learn(text, model="joint")


@pytest.mark.parametrize("model", ["per-frame", "tp-gmm"])
def test_components_auto_is_the_command_lines_bic(tmp_path, helplab_cli, model):
    # components="auto" is `lfd learn --components auto` (BIC over 1..10 under the cap), for the
    # per-frame model and for the joint TP-GMM: the same model, byte for byte.
    text = reaching_demonstrations()
    ours = helplab.TaskModel.learn(text, components="auto", alignment="resample", model=model)
    (tmp_path / "demos.csv").write_text(text)
    helplab_cli("lfd", "learn", tmp_path / "demos.csv", "--components", "auto", "--alignment", "resample",
                "--model", model, "--out", tmp_path / "cli.json")
    assert json.loads((tmp_path / "cli.json").read_text()) == json.loads(ours.to_json())


def test_the_isotropic_prior_is_learned_from_python_as_on_the_command_line(tmp_path, helplab_cli):
    # isotropic_prior=True is the studio's fusion: stated in the JSON (absent without it), the same model as
    # `helplab lfd learn --isotropic-prior`, a different reproduction from the same data than
    # without it, and refused for the TP-GMM (which has no per-frame fusion).
    text = reaching_demonstrations()
    prior = helplab.TaskModel.learn(text, components=2, alignment="resample", isotropic_prior=True)
    record = json.loads(prior.to_json())
    assert record["isotropic_prior"] is True
    plain = helplab.TaskModel.learn(text, components=2, alignment="resample")
    assert "isotropic_prior" not in json.loads(plain.to_json())  # written only when true
    (tmp_path / "demos.csv").write_text(text)
    helplab_cli("lfd", "learn", tmp_path / "demos.csv", "--components", "2", "--alignment", "resample",
                "--isotropic-prior", "--out", tmp_path / "cli.json")
    assert json.loads((tmp_path / "cli.json").read_text()) == record
    new_goal = [("goal", [12.0, 8.0])]
    with_prior = prior.reproduce(new_goal)["positions"]
    without = plain.reproduce(new_goal)["positions"]
    assert np.linalg.norm(with_prior[-1] - np.array([12.0, 8.0])) < 1.0
    assert with_prior.shape != without.shape or not np.allclose(with_prior, without)
    with pytest.raises(ValueError, match="isotropic prior"):
        helplab.TaskModel.learn(text, components=2, model="tp-gmm", isotropic_prior=True)


def test_a_c_contiguous_float64_array_is_fitted_in_place_and_other_layouts_are_copied():
    # The address help-lfd reads is numpy's own buffer for a C-contiguous float64 array; a
    # Fortran-ordered, strided or float32 array is copied (once) and fits the same model.
    x = np.ascontiguousarray(blobs(n=400, seed=3))
    address, borrowed = helplab._core._samples_address(x)
    assert borrowed and address == x.ctypes.data
    reference = helplab.GaussianMixture(3, random_state=5).fit(x)
    for other in [np.asfortranarray(x), np.repeat(x, 2, axis=0)[::2]]:
        address, borrowed = helplab._core._samples_address(other)
        assert not borrowed and address != other.ctypes.data
        again = helplab.GaussianMixture(3, random_state=5).fit(other)
        np.testing.assert_array_equal(again.means_, reference.means_)
    # A float32 array is converted to float64 by numpy (a copy), which is then read in place.
    single = x.astype(np.float32)
    address, _ = helplab._core._samples_address(single)
    assert address != single.ctypes.data
    fitted = helplab.GaussianMixture(3, random_state=5).fit(single)
    exact = helplab.GaussianMixture(3, random_state=5).fit(single.astype(np.float64))
    np.testing.assert_array_equal(fitted.means_, exact.means_)
    proba = reference.predict_proba(x)
    assert proba.shape == (400, 3) and proba.flags.c_contiguous and proba.dtype == np.float64


def test_scikit_learn_clone_pipeline_and_grid_search():
    sklearn = pytest.importorskip("sklearn")
    from sklearn.base import clone
    from sklearn.model_selection import GridSearchCV
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    x = blobs(n=600, seed=7)
    weights = np.full(3, 1 / 3)
    gm = helplab.GaussianMixture(3, tol=1e-4, random_state=2, weights_init=None)
    copy = clone(gm)
    assert type(copy) is type(gm) and copy is not gm
    assert copy.get_params() == gm.get_params()
    with pytest.raises(AttributeError, match="not fitted"):
        copy.means_
    # Arrays among the parameters are deep-copied by clone, as for scikit-learn's estimators.
    init = dict(weights_init=weights, means_init=x[:3], precisions_init=np.stack([np.eye(3)] * 3))
    cloned = clone(helplab.GaussianMixture(3, **init))
    assert cloned.means_init is not init["means_init"]
    np.testing.assert_array_equal(cloned.means_init, init["means_init"])

    pipe = make_pipeline(StandardScaler(), helplab.GaussianMixture(3, random_state=0)).fit(x)
    scaled = StandardScaler().fit_transform(x)
    assert pipe.score(x) == pytest.approx(helplab.GaussianMixture(3, random_state=0).fit(scaled).score(scaled))

    search = GridSearchCV(helplab.GaussianMixture(random_state=0), {"n_components": [1, 2, 3, 4]}, cv=3).fit(x)
    assert search.best_params_["n_components"] >= 3, search.cv_results_["mean_test_score"]
    assert isinstance(search.best_estimator_, helplab.GaussianMixture)
    assert np.isfinite(search.score(x))
    assert sklearn.base.is_outlier_detector(gm) is False


def test_gmr_far_from_every_component_raises_instead_of_returning_nan():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(200, 2))
    gmr = helplab.GMR(helplab.GaussianMixture(2, random_state=0).fit(x))
    gmr.predict(np.array([[0.5]]), [0])
    with pytest.raises(ValueError, match="too far from every component"):
        gmr.predict(np.array([[0.5], [1e300]]), [0])


@pytest.mark.parametrize("covariance_type", ["full", "tied", "diag", "spherical"])
def test_fitted_attributes_are_writable_and_predictions_follow(covariance_type):
    # Set weights_, means_ and covariances_ as scikit-learn users do: precisions_ and
    # precisions_cholesky_ are recomputed, and score_samples, predict_proba and predict equal
    # scikit-learn's on the same parameters (whose predictions read precisions_cholesky_).
    sklearn_mixture = pytest.importorskip("sklearn.mixture")
    x = blobs(n=600, seed=9)
    gm = helplab.GaussianMixture(3, covariance_type=covariance_type, random_state=0).fit(x)
    before = gm.score_samples(x)
    weights = np.array([0.5, 0.3, 0.2])
    means = gm.means_ + 0.5
    covariances = gm.covariances_ * 1.5
    gm.weights_ = weights
    gm.means_ = means
    gm.covariances_ = covariances
    np.testing.assert_array_equal(gm.weights_, weights)
    np.testing.assert_array_equal(gm.means_, means)
    np.testing.assert_array_equal(gm.covariances_, covariances)
    if covariance_type in ("full", "tied"):
        np.testing.assert_allclose(gm.precisions_, np.linalg.inv(covariances), rtol=1e-10, atol=1e-12)
        p = gm.precisions_cholesky_
        np.testing.assert_allclose(p @ np.swapaxes(p, -1, -2), gm.precisions_, rtol=1e-10, atol=1e-12)
    else:
        np.testing.assert_allclose(gm.precisions_, 1 / covariances, rtol=1e-12)
        np.testing.assert_allclose(gm.precisions_cholesky_, 1 / np.sqrt(covariances), rtol=1e-12)
    assert not np.allclose(gm.score_samples(x), before)
    theirs = sklearn_mixture.GaussianMixture(3, covariance_type=covariance_type)
    theirs.weights_, theirs.means_, theirs.covariances_ = weights, means, covariances
    theirs.precisions_cholesky_ = gm.precisions_cholesky_
    np.testing.assert_allclose(gm.score_samples(x), theirs.score_samples(x), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(gm.predict_proba(x), theirs.predict_proba(x), atol=1e-10)
    np.testing.assert_array_equal(gm.predict(x), theirs.predict(x))
    # Draws follow the new means; a pickled copy keeps what was set.
    samples, labels = gm.sample(3000)
    for c in range(3):
        np.testing.assert_allclose(samples[labels == c].mean(axis=0), means[c], atol=0.25)
    copy = pickle.loads(pickle.dumps(gm))
    np.testing.assert_array_equal(copy.covariances_, covariances)
    np.testing.assert_array_equal(copy.score_samples(x), gm.score_samples(x))


@pytest.mark.parametrize("covariance_type", ["full", "tied", "diag", "spherical"])
def test_setting_a_precision_recomputes_the_covariances(covariance_type):
    x = blobs(n=600, seed=10)
    gm = helplab.GaussianMixture(3, covariance_type=covariance_type, random_state=0).fit(x)
    other = helplab.GaussianMixture(3, covariance_type=covariance_type, random_state=1).fit(x + 1.0)
    gm.precisions_cholesky_ = other.precisions_cholesky_
    np.testing.assert_allclose(gm.covariances_, other.covariances_, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(gm.precisions_, other.precisions_, rtol=1e-10, atol=1e-12)
    fitted = helplab.GaussianMixture(3, covariance_type=covariance_type, random_state=0).fit(x)
    gm.precisions_ = fitted.precisions_
    np.testing.assert_allclose(gm.covariances_, fitted.covariances_, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(gm.score_samples(x), fitted.score_samples(x), rtol=1e-10)


def test_writable_attributes_are_checked():
    x = blobs(n=300, seed=11)
    with pytest.raises(AttributeError, match="not fitted"):
        helplab.GaussianMixture(2).means_ = np.zeros((2, 3))
    gm = helplab.GaussianMixture(2, random_state=0).fit(x)
    kept = gm.score_samples(x)
    with pytest.raises(ValueError, match="sum to 1"):
        gm.weights_ = [0.5, 0.6]
    with pytest.raises(ValueError, match="positive"):
        gm.weights_ = [1.5, -0.5]
    with pytest.raises(ValueError, match="3 values for a mixture of 2 components"):
        gm.weights_ = [0.2, 0.3, 0.5]
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        gm.means_ = np.zeros((2, 2))
    with pytest.raises(ValueError, match="not finite"):
        gm.means_ = np.full((2, 3), np.nan)
    with pytest.raises(ValueError, match=r"covariances_ has shape \(2, 3\)"):
        gm.covariances_ = np.ones((2, 3))
    with pytest.raises(ValueError, match="not symmetric positive definite"):
        gm.covariances_ = -np.stack([np.eye(3)] * 2)
    with pytest.raises(ValueError, match="not symmetric positive definite"):
        gm.covariances_ = np.stack([np.eye(3) + np.triu(np.ones((3, 3)), 1)] * 2)
    with pytest.raises(ValueError, match="precision 1 is not symmetric positive definite"):
        gm.precisions_ = np.stack([np.eye(3), np.zeros((3, 3))])
    diag = helplab.GaussianMixture(2, covariance_type="diag", random_state=0).fit(x)
    with pytest.raises(ValueError, match="not symmetric positive definite"):
        diag.covariances_ = np.array([[1.0, 1.0, -1.0], [1.0, 1.0, 1.0]])
    with pytest.raises(ValueError, match="positive"):
        diag.precisions_cholesky_ = np.array([[1.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
    with pytest.raises(ValueError, match=r"shape \(2, 3, 3\): a diag mixture of 2 components and 3 features takes shape \(2, 3\)"):
        diag.covariances_ = np.stack([np.eye(3)] * 2)
    with pytest.raises(AttributeError):
        del gm.means_
    # A refused value changes nothing.
    np.testing.assert_array_equal(gm.score_samples(x), kept)
