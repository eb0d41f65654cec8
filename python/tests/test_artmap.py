"""The Fuzzy ARTMAP estimators: scikit-learn API, incremental learning, persistence, interoperability with the CLI."""

import json
import pickle

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.datasets import load_iris
from sklearn.model_selection import GridSearchCV, StratifiedKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import MinMaxScaler

from blindfold import FuzzyARTMAP, SimplifiedFuzzyARTMAP
from conftest import run_cli

ESTIMATORS = [SimplifiedFuzzyARTMAP, FuzzyARTMAP]


def iris_strings():
    X, y = load_iris(return_X_y=True)
    return X, np.array(["setosa", "versicolor", "virginica"])[y]


def circle_in_square(n, seed):
    """The paper's benchmark: uniform points, label 1 inside the circle of area 1/2 centred in the unit square."""
    rng = np.random.default_rng(seed)
    X = rng.random((n, 2))
    r2 = 0.5 / np.pi
    y = (((X - 0.5) ** 2).sum(axis=1) <= r2).astype(np.int64)
    return X, y


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_iris_unscaled_with_string_labels(cls):
    X, y = iris_strings()
    est = cls().fit(X, y)
    assert est.score(X, y) >= 0.9
    assert list(est.classes_) == ["setosa", "versicolor", "virginica"]
    assert est.predict(X).dtype.kind == "U"
    assert est.n_features_in_ == 4 and est.n_categories_ >= 3


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_clone_keeps_the_parameters_and_drops_the_fit(cls):
    X, y = iris_strings()
    est = cls(rho_a_bar=0.5, match_tracking="mt-").fit(X, y)
    c = clone(est)
    assert c.get_params() == est.get_params()
    assert not hasattr(c, "model_")
    assert np.array_equal(c.fit(X, y).predict(X), est.predict(X))
    est.set_params(rho_a_bar=0.7)
    assert est.get_params()["rho_a_bar"] == 0.7


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_pipeline_and_grid_search(cls):
    X, y = iris_strings()
    # A scaler in front: the estimator's bounds are then [0, 1] and cross-validation folds stay inside.
    pipe = make_pipeline(MinMaxScaler(clip=True), cls(bounds=(0.0, 1.0)))
    assert pipe.fit(X, y).score(X, y) >= 0.9
    cv = StratifiedKFold(5, shuffle=True, random_state=0)
    grid = GridSearchCV(pipe, {pipe.steps[-1][0] + "__rho_a_bar": [0.0, 0.5, 0.8]}, cv=cv, error_score="raise")
    grid.fit(X, y)
    assert grid.best_score_ >= 0.85
    # The estimator alone, clipping test points outside the training folds' bounds.
    grid = GridSearchCV(cls(out_of_bounds="clip"), {"rho_a_bar": [0.0, 0.7], "epochs": [1, 3]}, cv=cv,
                        error_score="raise")
    grid.fit(X, y)
    assert grid.best_score_ >= 0.85
    assert not np.any(np.isnan(grid.cv_results_["mean_test_score"]))


@pytest.mark.parametrize("cls", ESTIMATORS)
@pytest.mark.parametrize("labels", ["strings", "integers"])
def test_partial_fit_in_two_batches_equals_one_epoch_of_fit(cls, labels):
    X, y = iris_strings()
    if labels == "integers":
        y = np.unique(y, return_inverse=True)[1] * 10 - 5  # integers, not 0..K-1
    rng = np.random.default_rng(3)
    order = rng.permutation(len(y))
    X, y = X[order], y[order]
    bounds = (X.min(axis=0), X.max(axis=0))
    A, B = slice(0, 60), slice(60, None)
    whole = cls(bounds=bounds).fit(X, y)
    parts = cls(bounds=bounds)
    parts.partial_fit(X[A], y[A], classes=np.unique(y))
    parts.partial_fit(X[B], y[B])
    assert np.array_equal(parts.weights_, whole.weights_)
    assert parts.n_categories_ == whole.n_categories_
    assert np.array_equal(parts.predict(X), whole.predict(X))
    assert parts.to_json() == whole.to_json()


def test_partial_fit_accepts_a_class_first_seen_in_a_later_batch():
    X, y = iris_strings()
    est = SimplifiedFuzzyARTMAP(bounds=(X.min(axis=0), X.max(axis=0)))
    est.partial_fit(X[:50], y[:50])
    est.partial_fit(X[50:], y[50:])
    assert list(est.classes_) == ["setosa", "versicolor", "virginica"]
    assert est.score(X, y) >= 0.9


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_save_load_and_pickle_predict_identically(cls, tmp_path):
    X, y = iris_strings()
    est = cls(rho_a_bar=0.3).fit(X, y)
    path = tmp_path / "model.json"
    est.save(path)
    loaded = cls.load(path)
    assert loaded.get_params() == est.get_params()
    assert np.array_equal(loaded.predict(X), est.predict(X))
    assert np.array_equal(loaded.weights_, est.weights_)
    assert np.array_equal(loaded.low_, est.low_) and np.array_equal(loaded.high_, est.high_)
    assert loaded.to_json() == est.to_json()
    again = pickle.loads(pickle.dumps(est))
    assert np.array_equal(again.predict(X), est.predict(X))
    # The file is the Rust library's envelope.
    doc = json.loads(path.read_text())
    assert doc["format"] == "fuzzy-artmap" and doc["schema_version"] == 1
    assert doc["metadata"]["classes"] == ["setosa", "versicolor", "virginica"]


def write_csv(path, X, y=None):
    cols = [f"x{i}" for i in range(X.shape[1])] + ([] if y is None else ["label"])
    rows = [",".join(map(repr, map(float, x))) + ("" if y is None else f",{int(t)}") for x, t in
            zip(X, y if y is not None else [None] * len(X))]
    path.write_text(",".join(cols) + "\n" + "\n".join(rows) + "\n")


def cli_predictions(cli, model, csv, out):
    run_cli(cli, "artmap", "predict", "--model", model, "--input", csv, "--output", out)
    # Columns row,label,category,match (header first): the label column.
    lines = out.read_text().split()
    assert lines[0].split(",")[:2] == ["row", "label"], lines[0]
    return np.array([line.split(",")[1] for line in lines[1:]], dtype=np.int64)


@pytest.mark.parametrize("options", [
    {},
    {"rho_a_bar": 0.6, "match_tracking": "mt-", "search": "exhaustive", "epochs": 2},
])
def test_python_and_cli_models_predict_identically(blindfold_cli, tmp_path, options):
    X, y = circle_in_square(2_000, 1)
    X_test, _ = circle_in_square(5_000, 2)
    y = y * 3 + 2  # labels 2 and 5: the CLI must print the same integers
    train, test = tmp_path / "train.csv", tmp_path / "test.csv"
    write_csv(train, X, y)
    write_csv(test, X_test)
    # Python trains on the same rows (bounds [0, 1]: the identity scaling, as the CLI's data).
    py = SimplifiedFuzzyARTMAP(bounds=(0.0, 1.0), **options).fit(X, y)
    py_model = tmp_path / "py.json"
    py.save(py_model)
    cli_model = tmp_path / "cli.json"
    args = ["artmap", "fit", "--train", train, "--model", cli_model]
    flags = {"rho_a_bar": "--rho-a-bar", "match_tracking": "--match-tracking", "search": "--search",
             "epochs": "--epochs"}
    for k, v in options.items():
        args += [flags[k], v]
    run_cli(blindfold_cli, *args)
    # The same network, bit for bit.
    assert json.loads(py_model.read_text())["model"] == json.loads(cli_model.read_text())["model"]
    expected = py.predict(X_test)
    assert set(np.unique(expected)) <= {2, 5}
    assert np.array_equal(cli_predictions(blindfold_cli, py_model, test, tmp_path / "a.csv"), expected)
    assert np.array_equal(cli_predictions(blindfold_cli, cli_model, test, tmp_path / "b.csv"), expected)
    # And the CLI's model loads in Python.
    from_cli = SimplifiedFuzzyARTMAP.load(cli_model)
    assert np.array_equal(from_cli.predict(X_test), expected)
    assert list(from_cli.classes_) == [2, 5]


def test_search_rule_and_match_tracking_are_parameters():
    # alpha = 1: the category of 0.1 has T = 0.3 < T_u = 1/3 for the input 0.5 but match 0.6 >= rho: the paper's
    # rule commits a new category, the exhaustive rule lets the old one learn (1992 paper, eq. 17).
    X, y = np.array([[0.1], [0.5]]), np.array([0, 0])
    kw = dict(rho_a_bar=0.5, alpha=1.0, bounds=(0.0, 1.0))
    assert SimplifiedFuzzyARTMAP(search="paper", **kw).fit(X, y).n_categories_ == 2
    assert SimplifiedFuzzyARTMAP(search="exhaustive", **kw).fit(X, y).n_categories_ == 1
    # Identical inputs with different labels: MT+ overflows and learns nothing, MT- and MT0 commit a duplicate.
    X, y = np.array([[0.3, 0.7], [0.3, 0.7]]), np.array([0, 1])
    plus = SimplifiedFuzzyARTMAP(match_tracking="mt+", bounds=(0.0, 1.0)).fit(X, y)
    assert plus.n_categories_ == 1 and plus.training_report_["overflows"] == 1
    for mt in ("mt-", "mt0"):
        assert SimplifiedFuzzyARTMAP(match_tracking=mt, bounds=(0.0, 1.0)).fit(X, y).n_categories_ == 2


def test_the_full_network_rejects_a_vigilance_that_merges_classes():
    X, y = iris_strings()
    # Under the paper's rule a one-hot code never resonates with another class's (T_j < T_u); searching
    # exhaustively with rho_b = 0 merges them, which leaves the map field unable to name a class.
    assert FuzzyARTMAP(rho_b=0.0).fit(X, y).n_art_b_categories_ == 3
    with pytest.raises(ValueError, match="rho_b"):
        FuzzyARTMAP(rho_b=0.0, search="exhaustive").fit(X, y)
