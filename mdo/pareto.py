"""The non-dominated (EP-optimal) subset of a set of points, exactly, in O(n log n) for up to
three criteria.

Every criterion is minimized. A point p is dominated when another point q has ``q <= p`` in
every criterion and ``q < p`` in at least one; equal points do not dominate each other (both
stay when neither is dominated by a third).

Sorted lexicographically, a point can only be dominated by points before it (a dominating q is
``<= p`` everywhere and differs, so it comes first), and a distinct earlier point dominates p
as soon as it is ``<=`` p in the criteria after the first. So one sweep in that order decides
every point against the non-dominated points seen so far:

- 1 or 2 criteria: the running minimum of the second criterion;
- 3 criteria: a staircase of the (second, third) values of the front so far, sorted by the
  second with the third falling, queried and updated by bisection (Kung et al. 1975, the
  sweep form);
- more: each point compared with the front so far in one numpy pass (sort-filter-skyline).

Measured in ``benchmarks/pareto.py``; checked against the brute force in
``tests/unit/mdo/test_pareto.py``.
"""

from __future__ import annotations

from bisect import bisect_right

import numpy as np


def non_dominated_mask(points: np.ndarray) -> np.ndarray:
    """Boolean mask (n,) of the non-dominated rows of ``points`` (n, k), all minimized.

    Raises ValueError for a non-2-D array or non-finite values.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2:
        raise ValueError(f"points: must be a 2-D array (n, k) (got shape {pts.shape})")
    n, k = pts.shape
    if n == 0:
        return np.zeros(0, dtype=bool)
    if not np.isfinite(pts).all():
        raise ValueError("points: must be finite")
    # unique rows in lexicographic order; duplicates share their representative's verdict
    unique, inverse = np.unique(pts, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    if k <= 2:
        keep = _sweep_two(unique if k == 2 else np.hstack([unique, np.zeros((len(unique), 1))]))
    elif k == 3:
        keep = _sweep_three(unique)
    else:
        keep = _sort_filter(unique)
    return keep[inverse]


def _sweep_two(u: np.ndarray) -> np.ndarray:
    """Unique lexicographically sorted rows (m, 2): dominated iff an earlier row has a
    second value <= this one's."""
    second = u[:, 1]
    earlier_min = np.concatenate([[np.inf], np.minimum.accumulate(second)[:-1]])
    return second < earlier_min


def _sweep_three(u: np.ndarray) -> np.ndarray:
    keep = np.zeros(len(u), dtype=bool)
    ys: list[float] = []  # staircase: second criterion, increasing
    zs: list[float] = []  # third criterion, strictly decreasing along it
    for i, (y, z) in enumerate(u[:, 1:].tolist()):
        j = bisect_right(ys, y)  # staircase points with second value <= y: ys[:j]
        if j and zs[j - 1] <= z:
            continue  # the smallest third value among them is <= z: dominated
        keep[i] = True
        # drop the staircase points this one dominates (second >= y and third >= z)
        end = j
        while end < len(ys) and zs[end] >= z:
            end += 1
        start = j - 1 if j and ys[j - 1] == y else j  # an equal second value is replaced too
        ys[start:end] = [y]
        zs[start:end] = [z]
    return keep


def _sort_filter(u: np.ndarray) -> np.ndarray:
    keep = np.zeros(len(u), dtype=bool)
    front = np.empty((0, u.shape[1] - 1))
    for i, p in enumerate(u[:, 1:]):
        if len(front) and np.any(np.all(front <= p, axis=1)):
            continue
        keep[i] = True
        front = np.vstack([front, p])
    return keep


def _normalized_front(points: np.ndarray) -> np.ndarray:
    """Each criterion scaled over the set: 0 at its best (ideal), 1 at its worst (nadir); a
    criterion constant over the set is 0 everywhere."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or len(pts) == 0:
        raise ValueError(f"points: must be a non-empty 2-D array (n, k) (got shape {pts.shape})")
    if not np.isfinite(pts).all():
        raise ValueError("points: must be finite")
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return (pts - lo) / span


def knee_point(points: np.ndarray) -> int:
    """Index of the knee of a non-dominated set (n, k), all criteria minimized.

    The knee is the point farthest from the hyperplane through the set's extreme points, on
    the ideal side (Das 1999; Deb and Gupta 2011's "maximum distance" knee): the design where a
    small gain in any one criterion costs a large loss in the others, chosen without weights.
    The criteria are first scaled to [0, 1] over the set (ideal 0, nadir 1), so their units do
    not matter. The extreme point of criterion i is the point with the lowest value of i (ties:
    the lowest sum of the others). When the extreme points do not span a hyperplane (two
    criteria share an extreme point) the plane through the unit intercepts, ``sum f = 1``, is
    used. A criterion constant over the set is left out; one point, or a set where every
    criterion is constant: index 0.
    """
    f = _normalized_front(points)
    f = f[:, f.max(axis=0) > 0]  # a criterion constant over the set decides nothing
    n, k = f.shape
    if n == 1 or k == 0:
        return 0
    if k == 1:
        return int(np.argmin(f[:, 0]))
    total = f.sum(axis=1)
    extremes = np.array([np.lexsort((total - f[:, i], f[:, i]))[0] for i in range(k)])
    normal = np.ones(k)
    if len(set(extremes.tolist())) == k:
        e = f[extremes]
        try:
            sol = np.linalg.solve(e, np.ones(k))  # plane n . f = 1 through every extreme point
            if np.isfinite(sol).all() and np.linalg.cond(e) < 1e12:
                normal = sol
        except np.linalg.LinAlgError:
            pass
    distance = (1.0 - f @ normal) / np.linalg.norm(normal)  # > 0 on the ideal side
    return int(np.argmax(distance))


def pseudo_weights(points: np.ndarray) -> np.ndarray:
    """Pseudo-weights (n, k) of a non-dominated set, all criteria minimized (Deb 2001, sec.
    8.7; pymoo's ``PseudoWeights``): ``w_i = (f_i,max - f_i) / (f_i,max - f_i,min)``, rows
    scaled to sum 1. A design's pseudo-weight of a criterion says how much of the way from
    the set's worst to its best value it went there, relative to the others: what preference
    the design stands for. A row whose criteria are all at their worst gets equal weights."""
    good = 1.0 - _normalized_front(points)
    s = good.sum(axis=1, keepdims=True)
    k = good.shape[1]
    return np.where(s > 0, good / np.where(s > 0, s, 1.0), 1.0 / k)
