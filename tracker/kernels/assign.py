"""The linear assignment problem, compiled, so that the frame loop needs no Python.

The shortest augmenting path method for rectangular cost matrices (Crouse, "On
implementing 2D rectangular assignment algorithms", IEEE TAES 2016; the method behind
``scipy.optimize.linear_sum_assignment``): rows are assigned one at a time along a
shortest path in reduced costs (Dijkstra over columns), then the duals are updated so
that every reduced cost stays non-negative. On ties the lowest reduced cost prefers an
unassigned column, and columns are scanned from the last, so that the result, including
which of several optimal assignments is returned, is the one scipy returns.
"""

import numpy as np
from numba import njit

INF = np.inf


@njit(cache=True)
def _augment_rows(cost, col4row, row4col):
    """Assign every row of ``cost`` (n_rows <= n_cols) to a distinct column at least
    total cost; fills ``col4row`` and ``row4col``. Returns False if no finite one exists."""
    nr, nc = cost.shape
    u = np.zeros(nr)
    v = np.zeros(nc)
    shortest = np.empty(nc)
    path = np.empty(nc, dtype=np.int64)
    remaining = np.empty(nc, dtype=np.int64)
    in_rows = np.empty(nr, dtype=np.bool_)
    in_cols = np.empty(nc, dtype=np.bool_)
    for cur in range(nr):
        shortest[:] = INF
        path[:] = -1
        in_rows[:] = False
        in_cols[:] = False
        for it in range(nc):
            remaining[it] = nc - it - 1
        n_rem = nc
        min_val = 0.0
        i = cur
        sink = -1
        while sink == -1:
            index = -1
            lowest = INF
            in_rows[i] = True
            for it in range(n_rem):
                j = remaining[it]
                r = min_val + cost[i, j] - u[i] - v[j]
                if r < shortest[j]:
                    path[j] = i
                    shortest[j] = r
                if shortest[j] < lowest or (shortest[j] == lowest and row4col[j] == -1):
                    lowest = shortest[j]
                    index = it
            min_val = lowest
            if min_val == INF:
                return False
            j = remaining[index]
            if row4col[j] == -1:
                sink = j
            else:
                i = row4col[j]
            in_cols[j] = True
            n_rem -= 1
            remaining[index] = remaining[n_rem]
        u[cur] += min_val
        for r in range(nr):
            if in_rows[r] and r != cur:
                u[r] += min_val - shortest[col4row[r]]
        for c in range(nc):
            if in_cols[c]:
                v[c] -= min_val - shortest[c]
        j = sink
        while True:
            r = path[j]
            row4col[j] = r
            nxt = col4row[r]
            col4row[r] = j
            j = nxt
            if r == cur:
                break
    return True


@njit(cache=True)
def linear_sum_assignment(cost):
    """(rows, cols) of a minimum-cost assignment of the smaller side of ``cost``, rows in
    increasing order, as ``scipy.optimize.linear_sum_assignment`` returns them."""
    nr, nc = cost.shape
    if nr == 0 or nc == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    if nr <= nc:
        col4row = np.full(nr, -1, dtype=np.int64)
        row4col = np.full(nc, -1, dtype=np.int64)
        if not _augment_rows(np.ascontiguousarray(cost), col4row, row4col):
            raise ValueError("cost matrix is infeasible")
        return np.arange(nr), col4row
    col4row = np.full(nc, -1, dtype=np.int64)
    row4col = np.full(nr, -1, dtype=np.int64)
    if not _augment_rows(np.ascontiguousarray(cost.T), col4row, row4col):
        raise ValueError("cost matrix is infeasible")
    order = np.argsort(col4row)
    return col4row[order], order.astype(np.int64)


@njit(cache=True)
def gated_pairs(d2, gate):
    """Rows and columns of the minimum-cost assignment in which leaving a row or a column
    unpaired costs ``gate**2``: the assignment of cost ``min(d2 - gate**2, 0)``, keeping the
    pairs within the gate (``d2 < gate**2``), rows in increasing order."""
    g2 = gate * gate
    cost = np.minimum(d2 - g2, 0.0)
    rows, cols = linear_sum_assignment(cost)
    keep = np.zeros(rows.shape[0], dtype=np.bool_)
    for n in range(rows.shape[0]):
        keep[n] = d2[rows[n], cols[n]] < g2
    return rows[keep], cols[keep]
