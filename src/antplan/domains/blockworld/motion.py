"""Move costs from a probabilistic roadmap over the free space (the paper's Lazy PRM).

One roadmap per environment: random collision-free samples plus the locations and the robot's
start, each connected to its nearest neighbours by straight segments that miss every (inflated)
obstacle. All-pairs shortest path lengths between the places, scaled and rounded to integers, are
then closed under shortest paths (Floyd-Warshall) so that the triangle inequality holds exactly:
every optimal planner, Fast Downward or the native one, then sees the same metric problem.

Lazy PRM defers the collision checks of roadmap edges until a candidate path uses them; the
shortest path it returns is the shortest path in the collision-free roadmap, which is what this
eager construction computes directly (see docs/environment.md for why we do not use OMPL).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from antplan.core.errors import AntplanError

MAX_MOVE_COST = 10**9
"""Largest move cost (a plan's cost stays far inside int64 and the native planner's 2^40)."""


class Unreachable(AntplanError):
    """Some place cannot be reached from another through the free space."""


def segments_hit_rects(p: np.ndarray, q: np.ndarray, rects: np.ndarray) -> np.ndarray:
    """For segments ``p[i] -> q[i]``, whether each intersects any axis-aligned rectangle.

    Liang-Barsky clipping, vectorised over segments and rectangles.
    """
    if len(rects) == 0:
        return np.zeros(len(p), dtype=bool)
    d = (q - p)[:, None, :]  # (S, 1, 2)
    lo = rects[None, :, :2]  # (1, R, 2)
    hi = rects[None, :, 2:]
    p3 = p[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - p3) / d
        t2 = (hi - p3) / d
    tmin = np.minimum(t1, t2)
    tmax = np.maximum(t1, t2)
    parallel = d == 0
    inside = (p3 >= lo) & (p3 <= hi)
    # For an axis the segment is parallel to: inside the slab means no constraint, else a miss.
    tmin = np.where(parallel, np.where(inside, -np.inf, np.inf), tmin)
    tmax = np.where(parallel, np.where(inside, np.inf, -np.inf), tmax)
    enter = np.maximum(np.maximum(tmin[..., 0], tmin[..., 1]), 0.0)
    leave = np.minimum(np.minimum(tmax[..., 0], tmax[..., 1]), 1.0)
    return (enter <= leave).any(axis=1)


def points_in_rects(points: np.ndarray, rects: np.ndarray) -> np.ndarray:
    if len(rects) == 0:
        return np.zeros(len(points), dtype=bool)
    p = points[:, None, :]
    return ((p >= rects[None, :, :2]) & (p <= rects[None, :, 2:])).all(axis=2).any(axis=1)


def roadmap_distances(
    places: np.ndarray,
    obstacles: np.ndarray,
    size: float,
    rng: np.random.Generator,
    samples: int,
    neighbours: int,
    robot_radius: float,
) -> np.ndarray:
    """Shortest collision-free roadmap path length between every pair of ``places`` (P x 2)."""
    inflated = obstacles.reshape(-1, 4).astype(float)
    if len(inflated):
        inflated = inflated + np.array([-1, -1, 1, 1]) * robot_radius
    if points_in_rects(places, inflated).any():
        raise Unreachable("a location or the start lies inside an obstacle")
    cand = rng.uniform(0.0, size, size=(samples * 2, 2))
    cand = cand[~points_in_rects(cand, inflated)][:samples]
    nodes = np.vstack([places, cand])
    tree = cKDTree(nodes)
    k = min(neighbours + 1, len(nodes))
    dist, idx = tree.query(nodes, k=k)
    src = np.repeat(np.arange(len(nodes)), k - 1)
    dst = idx[:, 1:].ravel()
    w = dist[:, 1:].ravel()
    n_p = len(places)
    # Place-place pairs come below, once each: coo_matrix sums duplicate entries.
    keep = (src < dst) & (dst >= n_p)
    src, dst, w = src[keep], dst[keep], w[keep]
    # Places see each other directly when the straight segment is free: exact for open space.
    pi, pj = np.triu_indices(n_p, 1)
    src = np.concatenate([src, pi])
    dst = np.concatenate([dst, pj])
    w = np.concatenate([w, np.linalg.norm(places[pi] - places[pj], axis=1)])
    free = ~segments_hit_rects(nodes[src], nodes[dst], inflated)
    src, dst, w = src[free], dst[free], w[free]
    graph = coo_matrix((w, (src, dst)), shape=(len(nodes), len(nodes))).tocsr()
    d = dijkstra(graph, directed=False, indices=np.arange(n_p))[:, :n_p]
    if not np.isfinite(d).all():
        raise Unreachable("some places are not connected by the roadmap")
    return d


def metric_costs(distances: np.ndarray, scale: float) -> np.ndarray:
    """Scale and round to integers, then close under shortest paths (exact triangle inequality)."""
    scaled = np.rint(distances * scale)
    if not np.isfinite(scaled).all() or (scaled > MAX_MOVE_COST).any():
        raise AntplanError(
            f"config: move costs above {MAX_MOVE_COST:,} (size x cost_scale too large)"
        )
    m = scaled.astype(np.int64)
    m = np.minimum(m, m.T)
    np.fill_diagonal(m, 0)
    for k in range(len(m)):
        m = np.minimum(m, m[:, k : k + 1] + m[k : k + 1, :])
    return m
