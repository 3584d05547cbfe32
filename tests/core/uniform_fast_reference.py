"""The session-7 per-element path of :mod:`fourtle.core.mesh_refine`, kept as the tests' reference.

The refinement no longer calls these (it proves the signs of linear forms, :func:`mesh_refine._prove`,
and walks a shared tree of orbit paths); ``test_uniform_fast`` and ``test_uniform_walk`` hold the new
path equal to this one.  Moved here verbatim from ``mesh_refine`` so the library ships no dead code.
"""

import numpy as np

from fourtle.core.mesh_refine import (_FLOAT_RANGE, _HALF, _INV64, _MOD_LOG2, _P, _ROLES, _U,  # noqa: F401
                                      element_roles)

_POW2: dict = {}


def _pow2_mod(kmax: int) -> np.ndarray:
    tab = _POW2.get("tab")
    if tab is None or tab.size <= kmax:
        n = max(kmax + 1, 2400)
        tab = np.empty(n, np.int64)
        v = 1
        for k in range(n):
            tab[k] = v
            v = (v * 2) % _P
        _POW2["tab"] = tab
    return tab


def _residue_edges(points: np.ndarray, triangles: np.ndarray, L_sq=None, level: int = 0):
    """``(R0, R1, e0)``: per element its squared edges ``e01, e12, e02`` on its own dyadic grid
    (unit ``2^e0``) modulo 2^64 (``R0 (T, 3)`` uint64) and modulo p (``R1 (T, 3)`` int64).

    With the float squared edges ``L_sq``: the residues modulo p only of the elements whose
    values in grid units are so large that the floats' bound on a difference at ``level`` may
    reach 2^62 (``R1`` is -1 for the others: their differences are read modulo 2^64 alone)."""
    c = points[triangles]  # (T, 3, 2)
    fr, ex = np.frexp(c)
    m = (fr * 2.0**53).astype(np.int64)  # exact: c = m·2^(ex - 53)
    q = ex.astype(np.int64)
    q[m == 0] = 1 << 20
    e0 = q.reshape(q.shape[0], 6).min(axis=1)
    k = q - e0[:, None, None]
    k[m == 0] = 0
    r64 = np.where(k < 64, m.view(np.uint64) << np.minimum(k, 63).astype(np.uint64), np.uint64(0))
    T = c.shape[0]
    R0 = np.empty((T, 3), np.uint64)
    for col, (u, w) in enumerate(((0, 1), (1, 2), (0, 2))):
        dx, dy = r64[:, w, 0] - r64[:, u, 0], r64[:, w, 1] - r64[:, u, 1]
        R0[:, col] = dx * dx + dy * dy  # wrapping: exact modulo 2^64
    if L_sq is None:
        big = np.arange(T)
    else:
        with np.errstate(over="ignore", invalid="ignore"):
            top = np.ldexp(L_sq.max(axis=1), -2 * (e0 - 53)) * (5.0**level * 2.0**-45)
        big = np.flatnonzero(~(top < 2.0**61))
    R1 = np.full((T, 3), -1, np.int64)
    if big.size:
        mb, kb = m[big], k[big]
        tab = _pow2_mod(int(kb.max()))
        rp = np.mod(mb, _P) * tab[kb] % _P
        for col, (u, w) in enumerate(((0, 1), (1, 2), (0, 2))):
            dx, dy = rp[:, w, 0] - rp[:, u, 0], rp[:, w, 1] - rp[:, u, 1]  # in (-p, p): squares < 2^62
            R1[big, col] = (dx * dx % _P + dy * dy % _P) % _P
    return R0, R1, e0 - 53


class _Vals:
    """Exact integers known by a float ``v``, an error bound ``e`` (``|v - exact| <= e``, natural
    units) and residues ``r0`` (mod 2^64), ``r1`` (mod p); arrays of one shape."""

    __slots__ = ("v", "e", "r0", "r1")

    def __init__(self, v, e, r0, r1):
        self.v, self.e, self.r0, self.r1 = v, e, r0, r1

    def take(self, sel):
        if self.r0 is None:
            return _Vals(self.v[sel], self.e[sel], None, None)
        return _Vals(self.v[sel], self.e[sel], self.r0[sel], self.r1[sel])


@np.errstate(all="ignore")
def _compare(x: _Vals, y: _Vals, scale):
    """``(sign, unsure)``: the exact sign of ``x - y`` where it is proved (``unsure`` False)."""
    diff = x.v - y.v
    ad = np.abs(diff)
    err = (x.e + y.e) * (1 + 4 * _U)
    by_float = ad * (1 - 2 * _U) > err
    sign = np.where(by_float, np.sign(diff), 0).astype(np.int8)
    if x.r0 is None:  # floats only
        return sign, ~by_float
    unsure = np.zeros(diff.shape, bool)
    i = np.flatnonzero(~by_float)
    if i.size:
        # |x - y| <= ad(1 + 2u) + err natural units, times 2^scale grid units
        bound = np.ldexp((ad[i] * (1 + 2 * _U) + err[i]) * (1 + 4 * _U), scale[i])
        r0 = x.r0[i] - y.r0[i]
        # below 2^62 grid units the difference is its residue mod 2^64 read as a signed integer
        small = bound < 2.0**62  # False for nan too
        s = np.sign(r0.view(np.int64)).astype(np.int8)
        # else, with residues mod p (-1: not computed), up to M/2 > 2^93 by Garner
        r1x, r1y = x.r1[i], y.r1[i]
        ok = small | ((bound < 2.0**_MOD_LOG2) & (r1x >= 0) & (r1y >= 0))
        g = np.flatnonzero(ok & ~small)
        if g.size:
            r0g, r1 = r0[g], (r1x[g] - r1y[g]) % _P
            k = (r1 - (r0g % np.uint64(_P)).astype(np.int64)) % _P * _INV64 % _P  # x - y ≡ r0 + 2^64·k (mod M)
            neg = (k > _HALF) | ((k == _HALF) & (r0g >= np.uint64(1 << 63)))
            s[g] = np.where((r0g == 0) & (k == 0), 0, np.where(neg, -1, 1))
        sign[i[ok]] = s[ok]
        unsure[i[~ok]] = True
    return sign, unsure


def _in_range(L_sq) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        return np.all((L_sq >= _FLOAT_RANGE[0]) & (L_sq <= _FLOAT_RANGE[1]), axis=1)


def _edge_vals(L_sq, R0, R1):
    with np.errstate(over="ignore", invalid="ignore"):
        return [_Vals(L_sq[:, k], L_sq[:, k] * (4.01 * _U), None if R0 is None else R0[:, k],
                      None if R1 is None else R1[:, k]) for k in range(3)]


def _roles_by_residues(points, triangles, L_sq, res, exact: bool = True):
    """:func:`element_roles` from the float squared edges and the residues (``res`` None: floats
    only): every comparison proved by floats or residues; the unproved elements (``unsure``, if
    any) by the exact integers, or with ``exact`` False left to the caller (their roles unknown)."""
    R0, R1, e0 = (None, None, np.zeros(L_sq.shape[0], np.int64)) if res is None else res
    E = _edge_vals(L_sq, R0, R1)
    scale = -2 * e0
    signs = np.empty((L_sq.shape[0], 3), np.int8)
    unsure = ~_in_range(L_sq)
    for k, (u, w) in enumerate(((0, 1), (0, 2), (1, 2))):
        sg, un = _compare(E[u], E[w], scale)
        signs[:, k] = sg
        unsure |= un
    roles = _ROLES[signs[:, 0] + 1, signs[:, 1] + 1, signs[:, 2] + 1].astype(np.int64)
    bad = np.flatnonzero(unsure)
    if bad.size and exact:
        roles[bad] = element_roles(points, triangles[bad])
    return roles, unsure


@np.errstate(all="ignore")
def _element_classes(L_sq, res, roles, level: int, unsure=None):
    """Per element: ``count (T,)`` its classes to ``level`` (``min(K, level + 1)``), and for
    ``j < level``: ``nx (T, level)`` the index of the class after class ``j`` (-1 where absent),
    ``ra, rb (T, level, 3)`` the roles of the middle children; and ``unsure (T,)`` the elements
    where the floats and residues did not decide (their rows are to be replaced).  ``res``:
    :func:`_residue_edges`; ``roles``: the exact :func:`element_roles`."""
    T = L_sq.shape[0]
    nx = np.full((T, level), -1, np.int64)
    ra = np.zeros((T, level, 3), np.intp)
    rb = np.zeros((T, level, 3), np.intp)
    count = np.ones(T, np.int64)
    bad = ~_in_range(L_sq) if unsure is None else unsure.copy()
    if level == 0 or T == 0:
        return count, nx, ra, rb, bad
    R0, R1, e0 = (None, None, np.zeros(T, np.int64)) if res is None else res
    scale = -2 * e0
    # the sorted triple (a, b, c) = (|PQ|², |PX|², |QX|²) from the exact roles
    edge_of = np.array([[-1, 0, 2], [0, -1, 1], [2, 1, -1]])
    sel = [edge_of[roles[:, 0], roles[:, 1]], edge_of[roles[:, 0], roles[:, 2]], edge_of[roles[:, 1], roles[:, 2]]]
    cols = np.stack(sel, axis=1)
    v = np.take_along_axis(L_sq, cols, 1)
    e = v * (4.01 * _U)
    if R0 is None:
        tri = [_Vals(v[:, k], e[:, k], None, None) for k in range(3)]
    else:
        r0 = np.take_along_axis(R0, cols, 1)
        r1 = np.take_along_axis(R1, cols, 1)
        tri = [_Vals(v[:, k], e[:, k], r0[:, k], r1[:, k]) for k in range(3)]
    idx = np.arange(T)
    hist = [tri]
    for j in range(level):
        a, b, c = hist[j]
        s = b.v + c.v
        dv = 2 * s - a.v
        de = (2 * (b.e + c.e) + a.e + 2.02 * _U * s + 1.01 * _U * np.abs(dv)) * (1 + 8 * _U)
        if R0 is None:
            d = _Vals(dv, de, None, None)
        else:
            d = _Vals(dv, de, 2 * (b.r0 + c.r0) - a.r0,
                      np.where(a.r1 >= 0, (2 * (b.r1 + c.r1) + (_P - a.r1)) % _P, -1))
        sc = scale[idx]
        smb, u1 = _compare(d, b, sc)
        smc, u2 = _compare(d, c, sc)
        sbc, u3 = _compare(b, c, sc)
        und = u1 | u2 | u3
        le_b, le_c = smb <= 0, smc <= 0

        def pick(cx, x, cy, y, z):  # where(cx, x, where(cy, y, z)) on _Vals
            fs = _Vals.__slots__ if R0 is not None else ("v", "e")
            out = [np.where(cx, getattr(x, f), np.where(cy, getattr(y, f), getattr(z, f))) for f in fs]
            return _Vals(*out, *([None, None] if R0 is None else []))

        na = pick(le_b, b, le_b, d, d)  # f: sorted (b, c, d), as f_arrays gives it
        nb = pick(le_c, c, le_b, d, b)
        nc = pick(le_c, d, le_c, c, c)
        nxt = np.full(idx.size, j + 1, np.int64)
        closed = np.zeros(idx.size, bool)
        for i in range(j + 1):
            # candidates: every entry within the floats' bounds of class i's; then proved equal (or not)
            cand = ~closed
            for x, y in zip((na, nb, nc), hist[i]):
                cand &= np.abs(x.v - y.v) * (1 - 2 * _U) <= (x.e + y.e) * (1 + 4 * _U)
            ci = np.flatnonzero(cand)
            if not ci.size:
                continue
            eq = np.ones(ci.size, bool)
            for x, y in zip((na, nb, nc), hist[i]):
                sg, un = _compare(x.take(ci), y.take(ci), sc[ci])
                und[ci] |= un & eq
                eq &= sg == 0
            hit = ci[eq]
            nxt[hit] = i
            closed[hit] = True
        bad[idx[und]] = True
        nx[idx, j] = nxt
        ra[idx, j] = _ROLES[smb + 1, smc + 1, sbc + 1]
        rb[idx, j] = _ROLES[smc + 1, smb + 1, 1 - sbc]
        keep = ~closed
        count[idx[keep]] += 1
        if j + 1 < level:
            idx = idx[keep]
            hist = [[v.take(keep) for v in h] for h in hist] + [[na.take(keep), nb.take(keep), nc.take(keep)]]
    return count, nx, ra, rb, bad
