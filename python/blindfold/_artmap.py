"""Fuzzy ARTMAP classifiers with the scikit-learn estimator API, on the Rust ``fuzzy-artmap`` library.

Two estimators share this module:

* :class:`SimplifiedFuzzyARTMAP`: ARTa plus integer class labels (no ARTb module), the model
  ``blindfold artmap fit`` makes; its saved JSON is read by ``blindfold artmap predict``.
* :class:`FuzzyARTMAP`: the full network (ARTa, ARTb, map field) with ARTb coding the one-hot vector of the
  class, as in Carpenter et al. (1992).

Inputs are scaled into [0, 1] per feature with bounds learned in ``fit`` (the data's min and max) or given as
``bounds``, and stored with the model. Fuzzy ART needs [0, 1] for complement coding; a value outside the bounds
at predict time is an error (``out_of_bounds="error"``, the default) or clipped when asked
(``out_of_bounds="clip"``), never silently.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from . import _native

_FORMAT_TAG = "blindfold.sklearn"
_FORMAT_VERSION = 1


def _atomic_write(path, text: str) -> None:
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=directory)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _json_label(v):
    """A label as a JSON value (numpy scalars to Python), or a clear error."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, (str, bool, int, float)) or v is None:
        return v
    raise ValueError(f"label {v!r} of type {type(v).__name__} cannot be saved as JSON: use str, int, float or bool labels")


class _ARTMAPBase(ClassifierMixin, BaseEstimator):
    """What both estimators share: validation, scaling bounds, label coding, persistence."""

    _kind = None  # "simplified" or "full"

    # ---- parameters -------------------------------------------------------------------------------------------
    def _check_params(self):
        def real(name, lo, hi, lo_open=False, hi_open=False):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, Real) or not np.isfinite(v):
                raise ValueError(f"{name} = {v!r} must be a finite real number")
            if (v < lo or (lo_open and v == lo)) or (v > hi or (hi_open and v == hi)):
                a, b = "(" if lo_open else "[", ")" if hi_open else "]"
                raise ValueError(f"{name} = {v!r} must be in {a}{lo}, {hi}{b}")

        real("rho_a_bar", 0.0, 1.0)
        real("alpha", 0.0, np.inf, lo_open=True)
        real("beta", 0.0, 1.0, lo_open=True)
        if not isinstance(self.match_tracking, str) or self.match_tracking.lower() not in ("mt+", "mt-", "mt0"):
            raise ValueError(f"match_tracking = {self.match_tracking!r}: expected 'mt+', 'mt-' or 'mt0'")
        if self.epsilon is not None:
            real("epsilon", -1.0, 1.0, lo_open=True, hi_open=True)
        if not isinstance(self.search, str) or self.search.lower() not in ("paper", "exhaustive"):
            raise ValueError(f"search = {self.search!r}: expected 'paper' or 'exhaustive'")
        if isinstance(self.epochs, bool) or not isinstance(self.epochs, Integral) or self.epochs < 1:
            raise ValueError(f"epochs = {self.epochs!r} must be an integer >= 1")
        if self.out_of_bounds not in ("error", "clip"):
            raise ValueError(f"out_of_bounds = {self.out_of_bounds!r}: expected 'error' or 'clip'")
        n = self.n_jobs
        if n is not None and (isinstance(n, bool) or not isinstance(n, Integral) or n == 0):
            raise ValueError(f"n_jobs = {n!r}: expected None, a positive integer, or -1 for every core")

    def _bounds_for(self, X):
        d = X.shape[1]
        if self.bounds is None:
            return X.min(axis=0).astype(np.float64), X.max(axis=0).astype(np.float64)
        try:
            low, high = self.bounds
            if isinstance(low, Real) and isinstance(high, Real):
                # One number each (the common case): checked as floats, a fifth of the time of the array checks.
                lo, hi = float(low), float(high)
                low = high = None
            else:
                low = np.broadcast_to(np.asarray(low, dtype=np.float64), (d,)).copy()
                high = np.broadcast_to(np.asarray(high, dtype=np.float64), (d,)).copy()
        except (TypeError, ValueError) as e:
            raise ValueError(
                f"bounds = {self.bounds!r}: expected (low, high), each a number or one value per feature ({d}): {e}"
            ) from None
        if low is None:
            valid = math.isfinite(lo) and math.isfinite(hi) and lo <= hi
        else:
            valid = np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(low <= high)
        if not valid:
            raise ValueError(f"bounds = {self.bounds!r}: must be finite with low <= high for every feature")
        return (np.full(d, lo), np.full(d, hi)) if low is None else (low, high)

    # ---- labels -----------------------------------------------------------------------------------------------
    def _encode(self, y, first, classes):
        """Integer codes for the network, extending the label table on first sight."""
        _check_targets(y)
        if first:
            self._int_labels = self._kind == "simplified" and y.dtype.kind in "iu"
            self._labels = []  # labels in code order (first appearance) unless integer labels are stored as is
            self._index = {}
            self._y_dtype = y.dtype
            self.classes_ = np.array([], dtype=y.dtype)
        elif (y.dtype.kind in "iu") != (self._y_dtype.kind in "iu") and self._int_labels:
            raise ValueError("partial_fit: labels changed kind; integer labels were used before")
        if classes is not None:
            self._add_classes(np.unique(np.asarray(classes)))
        if self._int_labels:
            uniq = _int_unique(y)
            if uniq.size and (uniq[0] < np.iinfo(np.int64).min or uniq[-1] > np.iinfo(np.int64).max):
                raise ValueError("integer labels must fit in int64")
            self._add_classes(uniq)
            return np.ascontiguousarray(y, dtype=np.int64)
        uniq, inverse = np.unique(y, return_inverse=True)
        # Codes by first appearance in the stream: the same for fit(A + B) and partial_fit(A), partial_fit(B).
        first_pos = np.full(uniq.size, y.size, dtype=np.int64)
        np.minimum.at(first_pos, inverse, np.arange(y.size))
        for k in np.argsort(first_pos, kind="stable"):
            self._register(uniq[k])
        self._add_classes(uniq)
        table = np.array([self._index[_key(u)] for u in uniq], dtype=np.int64)
        return table[inverse.reshape(-1)]

    def _register(self, label):
        key = _key(label)
        if key not in self._index:
            if self._kind == "full" and hasattr(self, "model_") and len(self._labels) >= self.model_.n_classes:
                raise ValueError(
                    f"class {label!r} was not among the classes of the first partial_fit "
                    f"({list(self._labels)}): pass classes=[...] to the first call"
                )
            self._index[key] = len(self._labels)
            self._labels.append(label)

    def _add_classes(self, labels):
        if labels.size:
            merged = np.concatenate([self.classes_.astype(object), labels.astype(object)])
            self.classes_ = np.unique(np.asarray(merged.tolist()))

    def _decode(self, codes):
        if self._int_labels:
            return codes.astype(self._y_dtype, copy=False)
        table = np.asarray(self._labels, dtype=self.classes_.dtype)
        return table[codes]

    # ---- fitting ----------------------------------------------------------------------------------------------
    def fit(self, X, y):
        """Trains a new network on the rows of ``X`` and labels ``y``, in order, for ``epochs`` epochs."""
        self._check_params()
        for attr in ("model_", "classes_", "low_", "high_", "feature_names_in_"):
            self.__dict__.pop(attr, None)
        return self._train(X, y, None, first=True, epochs=self.epochs, until=self.until_converged)

    def partial_fit(self, X, y, classes=None):
        """One epoch over ``X, y`` in order, on top of what was learned (the bounds are learned on the first call).

        ``partial_fit(A)`` then ``partial_fit(B)`` gives the network ``fit(A + B)`` gives with ``epochs=1`` when
        the bounds are the same: give ``bounds`` (learning them from the first batch puts later batches outside)."""
        first = not hasattr(self, "model_")
        if first:
            self._check_params()
        return self._train(X, y, classes, first=first, epochs=1, until=False)

    def _fit_input(self, X, y, reset):
        # Fast path as in predict: arrays already in the form validation would produce are checked here (shape) and
        # in Rust (finite values, bounds); anything else goes through scikit-learn's validation.
        if (type(X) is np.ndarray and X.dtype == np.float64 and X.ndim == 2 and X.flags.c_contiguous
                and type(y) is np.ndarray and y.ndim == 1 and y.dtype.kind in "iuUS"
                and X.shape[0] > 0 and X.shape[1] > 0 and not hasattr(self, "feature_names_in_")):
            if X.shape[0] != y.shape[0]:
                raise ValueError(
                    f"Found input variables with inconsistent numbers of samples: [{X.shape[0]}, {y.shape[0]}]"
                )
            if reset:
                self.n_features_in_ = X.shape[1]
            elif X.shape[1] != self.n_features_in_:
                raise ValueError(
                    f"X has {X.shape[1]} features, but {type(self).__name__} is expecting {self.n_features_in_} "
                    "features as input."
                )
            return X, y
        return validate_data(self, X, y, reset=reset, dtype=np.float64, order="C", ensure_all_finite=True)

    def _train(self, X, y, classes, first, epochs, until):
        X, y = self._fit_input(X, y, first)
        if first:
            self.low_, self.high_ = self._bounds_for(X)
        codes = self._encode(y, first, classes)
        if first:
            self.model_ = self._new_model(X.shape[1])
        self.training_report_ = dict(self.model_.train(X, self.low_, self.high_, self._clip, codes, epochs, until))
        return self

    @property
    def _clip(self):
        return self.out_of_bounds == "clip"

    # ---- prediction -------------------------------------------------------------------------------------------
    def predict(self, X):
        """The class of every row of ``X`` (test mode: the winning category, no vigilance test, no learning)."""
        check_is_fitted(self, "model_")
        return self._decode(self._predict_codes(self._predict_input(X)))

    def _predict_input(self, X):
        # Fast path for what the estimator would convert X to anyway (C-order float64, no feature names): the
        # checks scikit-learn's validation makes then cost more than the prediction; the finite and bounds checks
        # are made in Rust, in the same pass as the scaling.
        if (type(X) is np.ndarray and X.dtype == np.float64 and X.ndim == 2 and X.flags.c_contiguous
                and X.shape[0] > 0 and not hasattr(self, "feature_names_in_")):
            if X.shape[1] != self.n_features_in_:
                raise ValueError(
                    f"X has {X.shape[1]} features, but {type(self).__name__} is expecting {self.n_features_in_} "
                    "features as input."
                )
            return X
        return validate_data(self, X, reset=False, dtype=np.float64, order="C", ensure_all_finite=True)

    def _predict_codes(self, X):
        return self.model_.predict(X, self.low_, self.high_, self._clip, self.n_jobs)

    @property
    def n_categories_(self):
        """Committed ARTa categories."""
        check_is_fitted(self, "model_")
        return self.model_.categories

    @property
    def weights_(self):
        """ARTa's complement-coded weights ``(u, 1 - v)`` of every category, in the scaled space."""
        check_is_fitted(self, "model_")
        return self.model_.weights()

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = False
        tags.non_deterministic = False
        return tags

    # ---- persistence ------------------------------------------------------------------------------------------
    def _metadata(self):
        meta = {
            "format": _FORMAT_TAG,
            "version": _FORMAT_VERSION,
            "estimator": type(self).__name__,
            "params": {k: _jsonable(v) for k, v in self.get_params().items()},
            "n_features_in": int(self.n_features_in_),
            "low": [float(v) for v in self.low_],
            "high": [float(v) for v in self.high_],
            "integer_labels": bool(self._int_labels),
            "labels": [_json_label(v) for v in self._labels],
            "classes": [_json_label(v) for v in self.classes_],
            "y_dtype": self._y_dtype.str if self._y_dtype.kind != "O" else "object",
        }
        if hasattr(self, "feature_names_in_"):
            meta["feature_names_in"] = [str(v) for v in self.feature_names_in_]
        try:
            return json.dumps(meta)
        except (TypeError, ValueError) as e:
            raise ValueError(f"cannot save this model as JSON: {e}") from None

    def to_json(self) -> str:
        """The Rust library's model JSON, with this estimator's scaling, labels and parameters as metadata."""
        check_is_fitted(self, "model_")
        return self.model_.to_json(self._metadata())

    def save(self, path) -> None:
        """Writes :meth:`to_json` to ``path`` atomically."""
        _atomic_write(path, self.to_json())

    @classmethod
    def from_json(cls, text: str):
        """The estimator :meth:`to_json` wrote; a model file without metadata (``blindfold artmap fit``) loads
        with bounds [0, 1] and its integer labels."""
        model, meta = cls._native_class().from_json(text)
        if meta is None:
            est = cls._from_bare_model(model)
        else:
            meta = json.loads(meta)
            if meta.get("format") != _FORMAT_TAG or meta.get("estimator") != cls.__name__:
                raise ValueError(f"the metadata is not that of a {cls.__name__} (got {meta.get('estimator')!r})")
            params = dict(meta["params"])
            if isinstance(params.get("bounds"), list):
                params["bounds"] = tuple(params["bounds"])
            est = cls(**params)
            est.n_features_in_ = meta["n_features_in"]
            est.low_ = np.asarray(meta["low"], dtype=np.float64)
            est.high_ = np.asarray(meta["high"], dtype=np.float64)
            est._int_labels = meta["integer_labels"]
            est._y_dtype = np.dtype(object) if meta["y_dtype"] == "object" else np.dtype(meta["y_dtype"])
            est._labels = list(meta["labels"])
            est._index = {_key(v): i for i, v in enumerate(est._labels)}
            est.classes_ = np.asarray(meta["classes"], dtype=None if meta["y_dtype"] == "object" else est._y_dtype)
            if "feature_names_in" in meta:
                est.feature_names_in_ = np.asarray(meta["feature_names_in"], dtype=object)
        est.model_ = model
        return est

    @classmethod
    def load(cls, path):
        """Reads a file :meth:`save` (or ``blindfold artmap fit``) wrote."""
        with open(path, encoding="utf-8") as f:
            return cls.from_json(f.read())

    def __getstate__(self):
        state = self.__dict__.copy()
        if "model_" in state:
            state["model_"] = state["model_"].to_json()
        return state

    def __setstate__(self, state):
        if isinstance(state.get("model_"), str):
            state["model_"] = self._native_class().from_json(state["model_"])[0]
        self.__dict__.update(state)


def _int_unique(y):
    """``np.unique(y)`` of signed integer labels in a narrow range by counting (a third of the time of the sort for
    10,000 labels, the largest cost of ``fit`` outside the network); any other array through ``np.unique``."""
    if y.dtype.kind == "i" and y.size:
        lo, hi = int(y.min()), int(y.max())
        if hi - lo <= max(1024, 4 * y.size):
            v = y if lo == 0 and y.dtype == np.intp else y.astype(np.intp) - lo  # no wrap-around in a narrow type
            return (np.flatnonzero(np.bincount(v, minlength=hi - lo + 1)) + lo).astype(y.dtype)
    return np.unique(y)


def _check_targets(y):
    # Integer and string labels are always classes; the full check (which rejects continuous targets) costs more
    # than training a few thousand samples, so it runs only for the other kinds.
    if y.dtype.kind not in "iuUS":
        check_classification_targets(y)


def _jsonable(v):
    """Parameters as JSON values (arrays and tuples as lists, numpy scalars as Python numbers)."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (tuple, list)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    return v


def _key(label):
    """Dictionary key of a label: numpy scalars and Python scalars of equal value are the same label."""
    return label.item() if isinstance(label, np.generic) else label


class SimplifiedFuzzyARTMAP(_ARTMAPBase):
    """Simplified Fuzzy ARTMAP classifier: Fuzzy ART (ARTa) whose categories map to class labels.

    Parameters
    ----------
    rho_a_bar : float, default 0.0
        Baseline ARTa vigilance in [0, 1] (eq. 7); match tracking raises it per input and it is restored after.
    alpha : float, default 0.001
        Choice parameter > 0 (eq. 2).
    beta : float, default 1.0
        Learning rate in (0, 1]; 1 is fast learning, < 1 fast-commit slow-recode.
    match_tracking : {"mt+", "mt-", "mt0"}, default "mt+"
        MT+ (the paper), MT- (the Boston University code) or MT0 (eq. 36).
    epsilon : float or None, default None
        The match-tracking increment: 0.001 for MT+, -0.001 for MT-; must be None for MT0.
    search : {"paper", "exhaustive"}, default "paper"
        The paper's rule (the uncommitted node competes, categories with T_j < T_u are never searched) or an
        exhaustive search of every committed category first.
    epochs : int, default 1
        Passes over the data in ``fit`` (``partial_fit`` always makes one).
    until_converged : bool, default False
        Stop ``fit`` early at the first quiet epoch (``epochs`` is then the maximum).
    bounds : None or (low, high), default None
        Input scaling: None learns each feature's min and max in ``fit``; (low, high), numbers or one per
        feature, fixes them ((0, 1) keeps data already in [0, 1] unchanged, as ``blindfold artmap fit`` does).
    out_of_bounds : {"error", "clip"}, default "error"
        What a value outside the bounds at predict (or in ``partial_fit``) does.
    n_jobs : int or None, default None
        Threads for ``predict`` on large batches (None: 1, -1: every core); the predictions do not depend on it.
        Training is sequential by nature (each input sees what the previous ones learned).

    Labels: any hashable labels (saving needs str, int, float or bool). Integer labels are stored in the model
    as they are, so ``blindfold artmap predict`` prints them; other labels are stored as their index in order
    of first appearance (``labels_`` gives the table).
    """

    _kind = "simplified"

    def __init__(
        self,
        rho_a_bar=0.0,
        alpha=0.001,
        beta=1.0,
        match_tracking="mt+",
        epsilon=None,
        search="paper",
        epochs=1,
        until_converged=False,
        bounds=None,
        out_of_bounds="error",
        n_jobs=None,
    ):
        self.rho_a_bar = rho_a_bar
        self.alpha = alpha
        self.beta = beta
        self.match_tracking = match_tracking
        self.epsilon = epsilon
        self.search = search
        self.epochs = epochs
        self.until_converged = until_converged
        self.bounds = bounds
        self.out_of_bounds = out_of_bounds
        self.n_jobs = n_jobs

    @staticmethod
    def _native_class():
        return _native.SimplifiedModel

    def _new_model(self, dim):
        return _native.SimplifiedModel(
            dim, float(self.rho_a_bar), float(self.alpha), float(self.beta), self.search, self.match_tracking,
            None if self.epsilon is None else float(self.epsilon),
        )

    @property
    def labels_(self):
        """The label of each code the network stores (integer labels are stored as themselves)."""
        check_is_fitted(self, "model_")
        return None if self._int_labels else list(self._labels)

    @classmethod
    def _from_bare_model(cls, model):
        p = model.params()
        est = cls(
            rho_a_bar=p["rho_a_bar"], alpha=p["alpha"], beta=p["beta"], match_tracking=p["match_tracking"],
            epsilon=p["epsilon"], search=p["search"], bounds=(0.0, 1.0),
        )
        d = model.dim
        est.n_features_in_ = d
        est.low_, est.high_ = np.zeros(d), np.ones(d)
        est._int_labels, est._y_dtype = True, np.dtype(np.int64)
        est._labels, est._index = [], {}
        est.classes_ = np.unique(model.labels())
        return est


class FuzzyARTMAP(_ARTMAPBase):
    """Fuzzy ARTMAP classifier (ARTa, ARTb, map field; Carpenter et al. 1992) with ARTb on one-hot class codes.

    Parameters as :class:`SimplifiedFuzzyARTMAP`, plus:

    rho_b : float, default 1.0
        ARTb vigilance. One-hot codes of K classes are kept apart by any ``rho_b > 1 - 2/K``; a lower value merges
        classes and is rejected at fit.
    rho_ab : float, default 1.0
        Map-field vigilance (eq. 35); with fast learning every value in (0, 1] behaves the same.

    The classes are fixed by the first ``fit`` (or the ``classes`` of the first ``partial_fit``).
    """

    _kind = "full"

    def __init__(
        self,
        rho_a_bar=0.0,
        rho_b=1.0,
        rho_ab=1.0,
        alpha=0.001,
        beta=1.0,
        match_tracking="mt+",
        epsilon=None,
        search="paper",
        epochs=1,
        until_converged=False,
        bounds=None,
        out_of_bounds="error",
        n_jobs=None,
    ):
        self.rho_a_bar = rho_a_bar
        self.rho_b = rho_b
        self.rho_ab = rho_ab
        self.alpha = alpha
        self.beta = beta
        self.match_tracking = match_tracking
        self.epsilon = epsilon
        self.search = search
        self.epochs = epochs
        self.until_converged = until_converged
        self.bounds = bounds
        self.out_of_bounds = out_of_bounds
        self.n_jobs = n_jobs

    def _check_params(self):
        super()._check_params()
        for name in ("rho_b", "rho_ab"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, Real) or not (0.0 <= v <= 1.0):
                raise ValueError(f"{name} = {v!r} must be in [0, 1]")

    @staticmethod
    def _native_class():
        return _native.FullModel

    def _train(self, X, y, classes, first, epochs, until):
        if first:
            # The number of classes fixes ARTb's dimension: all of them are known now.
            X, y = self._fit_input(X, y, True)
            _check_targets(y)
            known = np.unique(y) if classes is None else np.unique(np.concatenate([np.unique(y), np.asarray(classes)]))
            self._pending_classes = known
        super()._train(X, y, classes, first, epochs, until)
        self._class_of_art_b()  # a rho_b that merged classes is an error of fit, not of a later predict
        return self

    def _new_model(self, dim):
        k = max(len(self._pending_classes), 1)
        for label in self._pending_classes:
            self._register(label)
        return _native.FullModel(
            dim, k, float(self.rho_a_bar), float(self.rho_b), float(self.rho_ab), float(self.alpha),
            float(self.beta), self.search, self.match_tracking,
            None if self.epsilon is None else float(self.epsilon),
        )

    def _encode(self, y, first, classes):
        _check_targets(y)
        if first:
            self._int_labels = False
            self._labels, self._index = [], {}
            self._y_dtype = y.dtype
            self.classes_ = np.unique(self._pending_classes)
            for label in self.classes_:
                self._register(label)
        uniq, inverse = np.unique(y, return_inverse=True)
        for u in uniq:
            if _key(u) not in self._index:
                raise ValueError(
                    f"class {u!r} was not among the classes of the first fit ({list(self._labels)}): "
                    "pass classes=[...] to the first partial_fit"
                )
        table = np.array([self._index[_key(u)] for u in uniq], dtype=np.int64)
        return table[inverse.reshape(-1)]

    def _predict_codes(self, X):
        art_b = self.model_.predict(X, self.low_, self.high_, self._clip, self.n_jobs)
        return self._class_of_art_b()[art_b]

    def _class_of_art_b(self):
        table = self.model_.class_of_art_b()
        if np.any(table < 0):
            raise ValueError(
                f"rho_b = {self.rho_b} merged the codes of several classes into one ARTb category: "
                f"use rho_b > 1 - 2/K (K = {self.model_.n_classes})"
            )
        return table

    @property
    def n_art_b_categories_(self):
        check_is_fitted(self, "model_")
        return self.model_.art_b_categories

    @classmethod
    def _from_bare_model(cls, model):
        raise ValueError("this model file has no class table: it was not saved by blindfold.FuzzyARTMAP")
