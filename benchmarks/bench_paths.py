"""Cost of frame(s) and of a hinted project() on splines of 10, 100 and 1000 waypoints,
next to frame(s) of a straight line measured in the same run.

Table look-up, not a scan: the times should stay nearly constant as the spline grows.
Run: .venv/bin/python benchmarks/bench_paths.py
"""

import time

import numpy as np

from pathfollow_drake.paths import SplinePath, StraightLine


def random_walk(n, seed=0):
    rng = np.random.default_rng(seed)
    steps = rng.normal(size=(n - 1, 3)) * [1.0, 1.0, 0.2]
    steps /= np.linalg.norm(steps, axis=1)[:, None]
    return np.vstack([[0, 0, 0.5], 0.5 + np.cumsum(0.5 * steps + [0.3, 0, 0], axis=0)])


def per_call(fn, args):
    t0 = time.perf_counter()
    for a in args:
        fn(a)
    return (time.perf_counter() - t0) / len(args)


def main():
    SplinePath(random_walk(3)).frame(0.1)  # load the compiled kernels once
    line = StraightLine([1.0, 0.1, 0.15], [1.0, 1.0, 0.05])
    t_line = per_call(line.frame, np.random.default_rng(1).uniform(0, 50, 3000))
    print(f"straight line: frame {t_line * 1e6:.1f} us")
    print(f"{'waypoints':>9} {'length m':>9} {'nodes':>7} {'build s':>8} "
          f"{'frame us':>9} {'/ line':>7} {'project us':>11}")
    for n in (10, 100, 1000):
        t0 = time.perf_counter()
        path = SplinePath(random_walk(n))
        build = time.perf_counter() - t0
        rng = np.random.default_rng(1)
        s = rng.uniform(0, path.length, 3000)
        t_frame = per_call(path.frame, s)
        points = [path.frame(x).r + rng.normal(scale=0.02, size=3) for x in s[:100]]
        t_proj = per_call(lambda ps, path=path: path.project(ps[0], s_hint=ps[1]),
                          list(zip(points, s)))
        print(f"{n:>9} {path.length:>9.1f} {len(path._s_nodes):>7} {build:>8.2f} "
              f"{t_frame * 1e6:>9.1f} {t_frame / t_line:>7.2f} {t_proj * 1e6:>11.1f}")


if __name__ == "__main__":
    main()
