"""Fit and predict speed on circle-in-the-square: blindfold (Rust) against artlib's C++ backend, one process.

    python bench/bench_artmap.py [N ...]

Both learn the same problem with the same parameters (simplified Fuzzy ARTMAP, rho_a_bar 0, alpha 0.001,
beta 1, MT+ epsilon 0.001, one epoch) from the same numpy arrays; test set 10,000 points. Times are the best of
several repeats and include each library's input preparation (blindfold: min/max scaling inside fit, bounds (0, 1); artlib:
prepare_data, i.e. normalisation and complement coding).
"""

import sys
import time

import numpy as np

import blindfold


def circle_in_square(n, seed):
    rng = np.random.default_rng(seed)
    X = rng.random((n, 2))
    return X, (((X - 0.5) ** 2).sum(axis=1) <= 0.5 / np.pi).astype(np.int64)


def interleaved(fs, repeats):
    """Best time of each function over `repeats` rounds, the functions taking turns in every round, so that a
    shared machine's load hits all of them alike."""
    best = [float("inf")] * len(fs)
    out = [None] * len(fs)
    for _ in range(repeats):
        for i, f in enumerate(fs):
            t0 = time.perf_counter()
            out[i] = f()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best, out


def main(sizes, repeats=30):
    try:
        from artlib.optimized.backends.cpp.FuzzyARTMAP import FuzzyARTMAP as ArtlibCpp
    except ImportError as e:  # the C++ backend ships as compiled wheels of artlib
        ArtlibCpp = None
        print(f"artlib's C++ backend is not available ({e}): blindfold only")
    X_test, y_test = circle_in_square(10_000, 2)
    print(f"circle-in-the-square, one epoch, test set {len(y_test)} points; best of {repeats}, interleaved")
    print(f"{'N':>7} {'library':<28} {'fit ms':>9} {'predict ms':>11} {'accuracy':>9} {'categories':>11}")
    result = {}
    for n in sizes:
        X, y = circle_in_square(n, 1)

        def bf_fit():
            # The domain is known: the unit square (as `blindfold artmap fit` assumes).
            return blindfold.SimplifiedFuzzyARTMAP(bounds=(0.0, 1.0)).fit(X, y)

        def al_fit():
            m = ArtlibCpp(rho=0.0, alpha=0.001, beta=1.0)
            m.module_a.set_data_bounds(np.zeros(2), np.ones(2))
            m.fit(m.prepare_data(X), y, match_tracking="MT+", epsilon=0.001)
            return m

        fits = [bf_fit] + ([al_fit] if ArtlibCpp else [])
        (t_fit, *a_fit), (bf, *al) = interleaved(fits, repeats)
        bf2 = blindfold.SimplifiedFuzzyARTMAP(bounds=(0.0, 1.0), n_jobs=2).fit(X, y)
        preds = [lambda: bf.predict(X_test), lambda: bf2.predict(X_test)]
        if ArtlibCpp:
            preds.append(lambda: al[0].predict(al[0].prepare_data(X_test)))
        (t_pred, t_pred2, *a_pred), (pred, pred2, *apred) = interleaved(preds, repeats)
        assert np.array_equal(pred, pred2)
        acc = float(np.mean(pred == y_test))
        print(f"{n:>7} {'blindfold (Rust)':<28} {t_fit * 1e3:>9.3f} {t_pred * 1e3:>11.3f} {acc:>9.4f} "
              f"{bf.n_categories_:>11}")
        print(f"{n:>7} {'blindfold, predict n_jobs=2':<28} {'':>9} {t_pred2 * 1e3:>11.3f}")
        if not ArtlibCpp:
            continue
        aacc = float(np.mean(apred[0] == y_test))
        print(f"{n:>7} {'artlib (C++ backend)':<28} {a_fit[0] * 1e3:>9.3f} {a_pred[0] * 1e3:>11.3f} {aacc:>9.4f} "
              f"{al[0].module_a.n_clusters:>11}")
        print(f"{n:>7} {'speed-up (n_jobs=1)':<28} {a_fit[0] / t_fit:>8.1f}x {a_pred[0] / t_pred:>10.1f}x")
        print(f"{n:>7} {'speed-up (n_jobs=2)':<28} {'':>9} {a_pred[0] / t_pred2:>10.1f}x")
        result[n] = {"fit": a_fit[0] / t_fit, "predict": a_pred[0] / t_pred, "predict_n_jobs_2": a_pred[0] / t_pred2}
    return result


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [1_000, 10_000])
