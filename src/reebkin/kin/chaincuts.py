"""A rigid trunk and a budget of rigid pieces along each end chain (Sec 2.5).

Options ``trunk: rigid`` and ``branch_segments`` of the cluster stage: the
segments of the threshold (:func:`reebkin.kin.rigidsegments.cluster_segments`)
are replaced by one trunk segment and, along each labelled end chain, the
contiguous pieces of least summed variance of their node distances (exact,
by dynamic programming).
"""

import numpy as np

from .branchlabels import _neighbours
from .rigidsegments import _relabel, _UnionFind, distance_variation

__all__ = ["segment_chains"]


def _components(labels, edges):
    """Split every label into its connected pieces; labels 0..S-1 by lowest node."""
    n = len(labels)
    uf = _UnionFind(n)
    for i, j in edges:
        if labels[i] == labels[j]:
            uf.union(i, j)
    return _relabel(np.array([uf.find(i) for i in range(n)]))


def _chain_order(name, end, node_branch, nb):
    """Nodes of one end chain from its end-point inwards."""
    order, prev, node = [], -1, end
    while node is not None:
        order.append(node)
        nxt = [m for m in nb[node] if m != prev and node_branch[m] == name and m not in order]
        prev, node = node, (nxt[0] if len(nxt) == 1 else None)
    return order


def _best_cuts(var, head, chain, pieces):
    """Cut `chain` (inward order reversed: trunk side first) after `head` into rigid pieces.

    Returns the piece index of each chain node (0: with `head`, the segment it hangs from).
    """
    m = len(chain)
    idx = list(head) + list(chain)
    sub = var[np.ix_(idx, idx)]
    h = len(head)

    def cost(lo, hi):                         # chain[lo:hi], plus the head when lo == 0 and joined
        return float(np.triu(sub[lo + h:hi + h, lo + h:hi + h], 1).sum())

    def head_cost(hi):
        return float(np.triu(sub[:hi + h, :hi + h], 1).sum())

    pieces = min(pieces, m)
    inf = np.inf
    # best[k][i]: least cost of chain[:i] in the head piece plus k further pieces.
    best = np.full((pieces + 1, m + 1), inf)
    back = np.zeros((pieces + 1, m + 1), dtype=np.int64)
    for i in range(m + 1):
        best[0, i] = head_cost(i)
    for k in range(1, pieces + 1):
        for i in range(k, m + 1):
            for j in range(k - 1, i):
                c = best[k - 1, j] + cost(j, i)
                if c < best[k, i] - 1e-18:
                    best[k, i], back[k, i] = c, j
    out = np.zeros(m, dtype=np.int64)
    i = m
    for k in range(pieces, 0, -1):
        j = back[k, i]
        out[j:i] = k
        i = j
    return out


def segment_chains(positions, labels, edges, node_branch, ends, *, trunk="threshold",
                   branch_segments=0):
    """Rigid trunk and a fixed number of rigid pieces along each end chain.

    Parameters
    ----------
    positions : (T, n, 3) float64
        Finite node tracks.
    labels : (n,) int64
        Segments from :func:`reebkin.kin.rigidsegments.cluster_segments`.
    edges : (e, 2) int64
    node_branch : sequence of str, length n
        From :func:`reebkin.kin.branchlabels.label_branches`.
    ends : dict str -> int
        End-point node of each labelled chain (from the same).
    trunk : {"threshold", "rigid"}
        ``"rigid"``: all trunk nodes form one segment.
    branch_segments : int
        Pieces per chain beyond the segment it hangs from; 0 keeps `labels`.

    Returns
    -------
    (n,) int64
        Segments, each connected, numbered by their lowest node.

    Notes
    -----
    A rigid body keeps every pairwise distance of its points. Each chain,
    ordered from the trunk outwards, is cut into ``branch_segments``
    contiguous pieces minimising the summed variance over the interval of the
    distances between the nodes of each piece (exact, by dynamic
    programming); its first nodes may instead join the segment the chain
    hangs from when they move rigidly with it. This replaces the threshold
    of Eq 10 inside the chains by a budget of segments, the human body's
    "certain number of branches" (Sec 1) made explicit per limb.

    Examples
    --------
    >>> a = 0.3 * np.arange(6.0)
    >>> x = np.zeros((6, 5, 3)); x[:, :3, 0] = [0, 1, 2]
    >>> for k, r in ((3, 0.5), (4, 1.5)):          # a link turning about (2.5, 0, 0)
    ...     x[:, k, 0], x[:, k, 1] = 2.5 + r * np.cos(a), r * np.sin(a)
    >>> e = np.array([[0, 1], [1, 2], [2, 3], [3, 4]])
    >>> segment_chains(x, np.arange(5), e, ("trunk",) + ("arm",) * 4, {"arm": 4},
    ...                branch_segments=1).tolist()
    [0, 0, 0, 1, 1]
    """
    labels = np.asarray(labels, dtype=np.int64).copy()
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    n = len(labels)
    branch = np.array(node_branch, dtype=object)
    if trunk == "rigid" and np.any(branch == "trunk"):
        labels[branch == "trunk"] = labels.max() + 1
    same = branch[edges[:, 0]] == branch[edges[:, 1]]
    if branch_segments > 0:
        nb = _neighbours(n, edges)
        fresh = labels.max() + 1
        ii, jj = np.triu_indices(n, 1)
        var = np.zeros((n, n))
        var[ii, jj] = distance_variation(positions, np.stack([ii, jj], axis=1)) ** 2
        var = np.nan_to_num(var + var.T)
        for name, end in sorted(ends.items()):
            chain = _chain_order(name, end, node_branch, nb)[::-1]
            attach = [m for m in nb[chain[0]] if node_branch[m] != name]
            if not attach:
                continue
            head = np.flatnonzero(labels == labels[attach[0]]).tolist()
            piece = _best_cuts(var, head, chain, branch_segments)
            for node, k in zip(chain, piece):
                labels[node] = labels[attach[0]] if k == 0 else fresh + k
            fresh += branch_segments + 1
        # A chain's first nodes may now share the trunk's segment.
        same = np.ones(len(edges), dtype=bool)
    return _components(labels, edges[same])
