"""scikit-learn's own estimator checks (``check_estimator``).

With the default ``out_of_bounds="error"`` one check fails, by design: ``check_classifiers_one_label`` fits on
one random sample and predicts another, whose values lie outside the feature bounds learned in ``fit``. Fuzzy ART
needs inputs in [0, 1]; the estimator then refuses to guess (a clear ``ValueError``) instead of clipping silently.
With ``out_of_bounds="clip"`` every check passes.
"""

import warnings

import pytest
from sklearn.utils.estimator_checks import check_estimator

from blindfold import FuzzyARTMAP, SimplifiedFuzzyARTMAP

EXPECTED_FAILURES = {
    "check_classifiers_one_label": "predicts on points outside the bounds learned in fit: a ValueError by design",
}


def failed_checks(estimator):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results = check_estimator(estimator, on_fail=None, on_skip=None)
    assert len(results) > 40
    return {r["check_name"]: r["exception"] for r in results if r["status"] == "failed"}


@pytest.mark.parametrize("cls", [SimplifiedFuzzyARTMAP, FuzzyARTMAP])
def test_check_estimator_default(cls):
    failed = failed_checks(cls())
    assert set(failed) == set(EXPECTED_FAILURES), failed
    assert "outside the bounds" in str(failed["check_classifiers_one_label"])


@pytest.mark.parametrize("cls", [SimplifiedFuzzyARTMAP, FuzzyARTMAP])
def test_check_estimator_with_clipping_passes_everything(cls):
    assert failed_checks(cls(out_of_bounds="clip")) == {}
