"""The derivation of the report's tables as it was before it ran in blocks of shapes (session 12):
the reference :meth:`fourtle.core.mesh_analysis._Tables._derive` is tested against, on the same
orbits, attribute by attribute."""

from __future__ import annotations

import numpy as np


def derive_whole(self, r, below, bins, bins_largest):
    """Everything else from the orbits' structure (``K, cs, off, shape, j, w``), the exact rank
    ``r`` of each class's key within its orbit, its bins ``bs, bg`` and ``below`` (its smallest
    angle below the threshold)."""
    S, K, cs = self.S, self.K, self.cs
    Ct = int(self.off[-1])
    # exact extremes of each orbit from the exact rank of every class's key within its orbit
    o = self.off[:-1]
    self.below = below
    big = self.shape * (int(K.max()) + 1)  # one increasing run per orbit: a segmented max
    big += r
    run = np.maximum.accumulate(big)
    rec = np.ones(Ct, dtype=bool)
    np.greater(big[1:], run[:-1], out=rec[1:])  # a new strict maximum of the key: a new smallest angle
    del big, run
    rec[o] = True
    self.rec_cls = np.flatnonzero(rec)
    self.rec_j = self.j[self.rec_cls]
    rec_counts = np.bincount(self.shape[self.rec_cls], minlength=S)
    self.rec_off = np.zeros(S + 1, dtype=np.int64)
    np.cumsum(rec_counts, out=self.rec_off[1:])
    self.jmin = self.rec_j[self.rec_off[1:] - 1]  # the last record: the first class of largest key
    zero = np.flatnonzero(r == 0)  # rank 0: the smallest key, the largest smallest angle
    sz = self.shape[zero]  # non-decreasing: every orbit has one; the first of each
    first = np.flatnonzero(np.concatenate([[True], sz[1:] != sz[:-1]])) if len(sz) else sz
    self.jmax = zero[first] - o
    del zero, sz, first
    two_cycle = (K - cs) == 2
    c1 = np.minimum(o + cs + 1, Ct - 1)
    self.jcyc = np.where(two_cycle & (r[c1] > r[o + cs]), cs + 1, cs)
    self.degrades = self.jmin > 0
    self.improves = r[o + self.jcyc] < r[o]
    # count ids: class j < cs takes 2^m C(m, j) (id j); a cycle class takes the cycle's
    # share, which depends on (cs, cycle length, position): ids P + 2g + position
    P = int(cs.max()) + 1 if S else 1
    L = K - cs
    g_key = cs * 2 + (L - 1)
    present = np.bincount(g_key) > 0 if S else np.zeros(0, dtype=bool)  # np.unique, without a sort
    groups = np.flatnonzero(present)
    g_of = (np.cumsum(present) - 1)[g_key]
    self.P = P
    self.groups = [(int(gk) // 2, int(gk) % 2 + 1) for gk in groups]  # (cs, L)
    # (a cycle class's id, P + 2g + (j - cs), is its shape's P + 2g - cs plus its j)
    cycle = self.cycle = self.j >= cs[self.shape]
    cid = (P + 2 * g_of.reshape(-1) - cs)[self.shape]
    cid += self.j
    np.copyto(cid, self.j, where=~cycle)
    self.cid = cid
    self.L_c = L[self.shape]
    self.n_ids = P + 2 * len(groups)
    self._wi = self.w[self.shape]  # (the weights per class: element counts)
    wc = self._wc = self._wi.astype(np.float64)  # exact: weights are element counts < 2^53
    nb, ng = len(bins) - 1, len(bins_largest) - 1
    flat = np.multiply(self.cid, nb)
    flat += self.bs
    self.W_s = np.bincount(flat, wc, self.n_ids * nb).reshape(self.n_ids, nb)
    np.multiply(self.cid, ng, out=flat)
    flat += self.bg
    self.W_g = np.bincount(flat, wc, self.n_ids * ng).reshape(self.n_ids, ng)
    del flat
    self.W_below = np.bincount(self.cid, wc * below, self.n_ids)
