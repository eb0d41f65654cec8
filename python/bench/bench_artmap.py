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


def best(f, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(sizes):
    try:
        from artlib.optimized.backends.cpp.FuzzyARTMAP import FuzzyARTMAP as ArtlibCpp
    except ImportError as e:  # the C++ backend ships as compiled wheels of artlib
        ArtlibCpp = None
        print(f"artlib's C++ backend is not available ({e}): blindfold only")
    X_test, y_test = circle_in_square(10_000, 2)
    print(f"{'N':>7} {'library':<22} {'fit ms':>9} {'predict ms':>11} {'accuracy':>9} {'categories':>11}")
    ratios = {}
    for n in sizes:
        X, y = circle_in_square(n, 1)
        repeats = 20 if n <= 10_000 else 5

        def bf_fit():
            # The domain is known: the unit square (as `blindfold artmap fit` assumes).
            return blindfold.SimplifiedFuzzyARTMAP(bounds=(0.0, 1.0)).fit(X, y)

        t_fit, bf = best(bf_fit, repeats)
        t_pred, pred = best(lambda: bf.predict(X_test), repeats)
        acc = float(np.mean(pred == y_test))
        print(f"{n:>7} {'blindfold (Rust)':<22} {t_fit * 1e3:>9.3f} {t_pred * 1e3:>11.3f} {acc:>9.4f} {bf.n_categories_:>11}")
        if ArtlibCpp is None:
            continue

        def al_fit():
            m = ArtlibCpp(rho=0.0, alpha=0.001, beta=1.0)
            m.module_a.set_data_bounds(np.zeros(2), np.ones(2))
            m.fit(m.prepare_data(X), y, match_tracking="MT+", epsilon=0.001)
            return m

        a_fit, al = best(al_fit, max(3, repeats // 4))
        a_pred, apred = best(lambda: al.predict(al.prepare_data(X_test)), max(3, repeats // 4))
        aacc = float(np.mean(apred == y_test))
        print(f"{n:>7} {'artlib (C++ backend)':<22} {a_fit * 1e3:>9.3f} {a_pred * 1e3:>11.3f} {aacc:>9.4f} "
              f"{al.module_a.n_clusters:>11}")
        ratios[n] = (a_fit / t_fit, a_pred / t_pred)
        print(f"{n:>7} {'speed-up':<22} {a_fit / t_fit:>8.1f}x {a_pred / t_pred:>10.1f}x")
    return ratios


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [1_000, 10_000])
