"""Bad inputs are a ValueError with a message that says what is wrong, never a crash of the interpreter."""

import numpy as np
import pytest
from sklearn.datasets import load_iris
from sklearn.exceptions import NotFittedError

from blindfold import FuzzyARTMAP, Nnc, PegInHoleEnv, SimplifiedFuzzyARTMAP

ESTIMATORS = [SimplifiedFuzzyARTMAP, FuzzyARTMAP]


@pytest.fixture
def iris():
    return load_iris(return_X_y=True)


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_nan_and_infinity(cls, iris):
    X, y = iris
    bad = X.copy()
    bad[3, 2] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        cls().fit(bad, y)
    est = cls().fit(X, y)
    with pytest.raises(ValueError, match="NaN"):
        est.predict(bad)
    bad[3, 2] = np.inf
    with pytest.raises(ValueError, match="infinity"):
        est.predict(bad)


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_wrong_shapes(cls, iris):
    X, y = iris
    est = cls().fit(X, y)
    with pytest.raises(ValueError, match="features"):
        est.predict(X[:, :3])
    with pytest.raises(ValueError, match="2D array"):
        est.predict(X[0])
    with pytest.raises(ValueError, match="inconsistent numbers of samples"):
        cls().fit(X, y[:-1])
    with pytest.raises(ValueError, match="0 sample"):
        cls().fit(X[:0], y[:0])
    with pytest.raises(ValueError, match="features"):
        est.partial_fit(X[:, :2], y)


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_wrong_dtypes(cls, iris):
    X, y = iris
    with pytest.raises(ValueError):
        cls().fit(np.array([["a", "b"], ["c", "d"]]), [0, 1])
    with pytest.raises(ValueError, match="[Cc]omplex"):
        cls().fit(X.astype(complex), y)
    with pytest.raises(ValueError, match="Unknown label type"):
        cls().fit(X, y + 0.5)
    # Integer and float32 inputs are converted once.
    X32 = X.astype(np.float32)
    assert cls().fit(X32, y).score(X32, y) > 0.9


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_out_of_bounds_at_predict(cls, iris):
    X, y = iris
    est = cls().fit(X, y)
    far = X[:5].copy()
    far[2, 1] = X[:, 1].max() + 1.0
    with pytest.raises(ValueError, match=r"X\[2, 1\] = .* outside the bounds"):
        est.predict(far)
    est.set_params(out_of_bounds="clip")
    assert est.predict(far).shape == (5,)


@pytest.mark.parametrize("cls", ESTIMATORS)
@pytest.mark.parametrize("param, value", [
    ("rho_a_bar", 1.5), ("rho_a_bar", -0.1), ("alpha", 0.0), ("beta", 0.0), ("beta", 2.0),
    ("match_tracking", "mt2"), ("epsilon", -0.5), ("search", "greedy"), ("epochs", 0), ("out_of_bounds", "wrap"),
    ("bounds", (0.0,)), ("bounds", (1.0, 0.0)),
])
def test_invalid_parameters_name_themselves(cls, iris, param, value):
    X, y = iris
    with pytest.raises(ValueError, match=param if param != "epsilon" else "epsilon"):
        cls(**{param: value}).fit(X, y)


def test_mt0_with_an_epsilon_is_rejected(iris):
    with pytest.raises(ValueError, match="epsilon"):
        SimplifiedFuzzyARTMAP(match_tracking="mt0", epsilon=0.01).fit(*iris)


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_predict_before_fit(cls, iris):
    with pytest.raises(NotFittedError):  # a ValueError too
        cls().predict(iris[0])


def test_corrupt_and_foreign_model_files(tmp_path, iris):
    for text, match in [("{", "truncated|EOF"), ('{"format": "x"}', "format|missing"), ("[]", "invalid type|expected")]:
        with pytest.raises(ValueError, match=match):
            SimplifiedFuzzyARTMAP.from_json(text)
    full = FuzzyARTMAP().fit(*iris).to_json()
    with pytest.raises(ValueError, match="expected `simplified_artmap`"):
        SimplifiedFuzzyARTMAP.from_json(full)


def test_environment_options_and_actions():
    env = PegInHoleEnv()
    with pytest.raises(ValueError, match="call reset"):
        env.step(0)
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['offset'\]"):
        env.reset(seed=1, options={"offset": [1, 2]})
    with pytest.raises(ValueError, match="geometry"):
        env.reset(seed=1, options={"geometry": "hexagon"})
    with pytest.raises(ValueError, match="offset_mm"):
        env.reset(seed=1, options={"offset_mm": [1.0]})
    with pytest.raises(ValueError, match="finite"):
        env.reset(seed=1, options={"offset_mm": [np.nan, 0.0]})
    with pytest.raises(ValueError, match="rz_deg"):
        env.reset(seed=1, options={"rz_deg": "ten"})
    with pytest.raises(ValueError, match="farther than"):
        env.reset(seed=1, options={"offset_mm": [40.0, 0.0]})
    env.reset(seed=1)
    for bad in (12, -1, 1.5, "Z-", None, True):
        with pytest.raises(ValueError, match="primitive motion"):
            env.step(bad)
    env.step(np.int64(5))
    with pytest.raises(ValueError, match="observation"):
        PegInHoleEnv(observation="image")
    with pytest.raises(ValueError, match="max_steps"):
        PegInHoleEnv(max_steps=0)
    with pytest.raises(ValueError, match="unknown field|sensor"):
        PegInHoleEnv(nnc_config="[sensor]\nnope = 1\n")


def test_policy_inputs():
    nnc = Nnc()
    with pytest.raises(ValueError, match="shape"):
        nnc.act(np.zeros(5))
    with pytest.raises(ValueError, match="numeric"):
        nnc.act(np.array(["a"] * 6))
    with pytest.raises(ValueError, match=r"obs\[1\] = NaN"):
        nnc.act(np.array([0.5, np.nan, 0.5, 0.5, 0.5, 0.5]))
    with pytest.raises(ValueError, match=r"obs\[0\] = 1.5"):
        nnc.act(np.array([1.5, 0.5, 0.5, 0.5, 0.5, 0.5]))
    with pytest.raises(ValueError, match="primitive motion"):
        nnc.learn(np.full(6, 0.5), 13, np.full(6, 0.5))
    assert nnc.act(np.full(6, 0.5)) == 5  # free space: Z-
    with pytest.raises(ValueError, match="PKB|pkb|JSON|json"):
        Nnc(pkb='{"format": "nope"}')
