"""The compiled OBJ fast path: two numba passes over the file's bytes, by chunks of whole
lines on threads: the first counts each chunk's lines, v / vt / vn rows, triangles and
polygons (face tokens 8 bytes at a time where it can) and tells whether a byte needs the
careful checks below (not ASCII, NUL, CR, backslash); the second, knowing where each
chunk's rows start, writes every number and index in its final place (no per-line arrays,
no concatenation of the big arrays). In the second, runs of the common lines (``v x y z``,
``vn x y z``, ``vt u v``, ``f p/t/n ...``) go through a small kernel of their own
(:func:`_fast_lines`), every other line through the general code.

``scan_bytes(data)`` reads the common case of an OBJ file, the case exporters write, at
hundreds of MB/s, and gives exactly the arrays of the general parser (:mod:`rasterlab.io.obj`)
or declines. It declines (returns None) for everything it does not fully understand, and
the general parser then reads the file and gives the messages of docs/bad-input.md:

- bytes that are not UTF-8 (so UTF-16 and UTF-32), a NUL, a BOM character other than one
  at the very start (skipped), lone CR line ends, or a backslash anywhere (continuation
  lines); non-ASCII characters are read only in the lines left to the general line handler
  and in comments (anywhere else, a non-ASCII character, even a Unicode space, declines);
- any error: a malformed number or index, ``nan`` / ``inf``, a magnitude above 1e30, a wrong
  count of numbers, index 0, an index out of range, a face that mixes forms;
- face vertices with empty trailing fields (``1/``, ``1//``, ``1/2/``).

Numbers are converted exactly as Python's ``float`` does (:mod:`rasterlab.io.obj_bytes`).

Lines other than ``v``, ``vt``, ``vn``, ``f``, ``fo`` and the silent ``o``, ``g``, ``s``
(``usemtl``, ``mtllib``, unknown keywords) are returned by position for the general
parser's line handler, so their warnings are the same.

It imports numba at module level; the core imports it only inside :mod:`rasterlab.io.obj`.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numpy as np
from numba import njit

from rasterlab.io.obj_bytes import (
    _BACKSLASHES,
    _F,
    _HASHES,
    _HIGH,
    _OTHER,
    _POW10,
    _U0,
    _V,
    _VN,
    _VT,
    _at,
    _byte_chunks,
    _careful,
    _float_at,
    _has_control,
    _has_zero_byte,
    _index_at,
    _is_space,
    _is_special,
    _kind,
    _load8,
    _token_starts,
)
from rasterlab.kernel_cache import ship
from rasterlab.limits import MAX_COORDINATE
from rasterlab.threads import thread_count

# kernel status codes
OK = 0
DECLINE = 1


class FastScan(NamedTuple):
    """What the fast path read: the final arrays of the file's v / vt / vn / f lines.

    positions (P, 3), uvs (T, 2), normals (N, 3) float64; face_pos, face_uv, face_nrm
    (F, 3) int32 (-1 where a face gave no texture / normal index); tri_owner (F,) int64,
    the polygon (kept face line) of each triangle; other (K, 4) int64 (start byte, end
    byte, line number, polygons before it) of the lines left to the general line handler;
    short_faces (S,) int64 the line numbers of faces with fewer than 3 vertices; data the
    bytes those positions refer to (the file's, CRLF turned into LF).
    """

    positions: np.ndarray
    uvs: np.ndarray
    normals: np.ndarray
    face_pos: np.ndarray
    face_uv: np.ndarray
    face_nrm: np.ndarray
    tri_owner: np.ndarray
    other: np.ndarray
    short_faces: np.ndarray
    data: bytes


# the counts of pass 1 per chunk (_count_chunk), and the bases pass 2 starts from
_C_LINES, _C_V, _C_VT, _C_VN, _C_TRI, _C_POLY = 0, 1, 2, 3, 4, 5
_NCOUNTS = 6


@njit(cache=True, inline="always")
def _fan_triangle(fp, ft, fn, owner, k, poly, p0, t0, n0, p1, t1, n1, p2, t2, n2):
    """Triangle ``k`` of polygon ``poly``'s fan: corners (p, t, n) 0, 1 and 2 into the
    face arrays (a polygon's corners 0, i - 1, i)."""
    fp[k, 0] = p0
    fp[k, 1] = p1
    fp[k, 2] = p2
    ft[k, 0] = t0
    ft[k, 1] = t1
    ft[k, 2] = t2
    fn[k, 0] = n0
    fn[k, 1] = n1
    fn[k, 2] = n2
    owner[k] = poly


@njit(cache=True, nogil=True)
def _count_chunk(b, lo, hi, counts):
    """Pass 1 over the bytes lo..hi-1 (whole lines): ``counts`` (_NCOUNTS,) gets the lines,
    the v / vt / vn lines, and the triangles and polygons (face lines of 3 or more vertex
    tokens) the face lines will make, so that pass 2 writes every row in its place.

    Returns whether one of the bytes is special (:func:`_is_special`: not ASCII, NUL, CR,
    a backslash); every byte is looked at, 8 at a time where it can."""
    lines = 0
    nv = 0
    nt = 0
    nn = 0
    ntri = 0
    npoly = 0
    special = False
    high = _U0  # the OR of the words read 8 bytes at a time: non-ASCII bytes set bit 7s
    i = lo
    while i < hi:
        while i < hi and _is_space(_at(b, i)):
            i += 1
        j = i
        while i < hi:
            c = _at(b, i)
            if _is_space(c) or c == 35 or c == 10:
                break
            special |= _is_special(c)
            i += 1
        k = _kind(b, j, i)
        if k == _F:
            tokens = 0
            in_token = False
            # 8 bytes at a time while they hold neither '#' nor a byte below 0x20 (LF,
            # tab, the other white space but ' ', NUL, CR), then one at a time
            while i + 8 <= hi:
                w = _load8(b, i)
                if _has_control(w) or _has_zero_byte(w ^ _HASHES):
                    break
                high |= w
                special |= _has_zero_byte(w ^ _BACKSLASHES)
                starts, in_token = _token_starts(w, in_token)
                tokens += starts
                i += 8
            while i < hi:
                c = _at(b, i)
                if c == 10 or c == 35:
                    break
                special |= _is_special(c)
                if _is_space(c):
                    in_token = False
                elif not in_token:
                    in_token = True
                    tokens += 1
                i += 1
            if tokens >= 3:
                ntri += tokens - 2
                npoly += 1
        elif k == _V:
            nv += 1
        elif k == _VT:
            nt += 1
        elif k == _VN:
            nn += 1
        while i + 8 <= hi:  # 8 bytes at a time while none is below 0x20 (LF, NUL, CR...)
            w = _load8(b, i)
            if _has_control(w):
                break
            high |= w
            special |= _has_zero_byte(w ^ _BACKSLASHES)
            i += 8
        while i < hi:
            c = _at(b, i)
            if c == 10:
                break
            special |= _is_special(c)
            i += 1
        lines += 1
        i += 1  # past the LF
    counts[_C_LINES] = lines
    counts[_C_V] = nv
    counts[_C_VT] = nt
    counts[_C_VN] = nn
    counts[_C_TRI] = ntri
    counts[_C_POLY] = npoly
    return special or (high & _HIGH) != _U0


@njit(cache=True, nogil=True)
def _grow(a, n):
    """``a`` (rows, C) int64, or a copy with twice the rows when row n does not fit."""
    if n < a.shape[0]:
        return a
    out = np.empty((2 * a.shape[0], a.shape[1]), np.int64)
    for r in range(n):  # element by element: a slice assignment compiles numba's
        for c in range(a.shape[1]):  # shape-mismatch error (seconds of compile)
            out[r, c] = a[r, c]
    return out


# the state _fast_lines and _parse_chunk hand each other: rows, triangles, polygons, the
# line number and the largest 0-based index of each stream
_S_LINE, _S_V, _S_VT, _S_VN, _S_TRI, _S_POLY, _S_MP, _S_MT, _S_MN = range(9)
_NSTATE = 9


@njit(cache=True, nogil=True)
def _fast_lines(b, i, hi, st, pow10, pos, uv, nrm, fp, ft, fn, owner):
    """Read the common lines from byte i (a line start) on, each by a loop of its own:
    "v x y z", "vn x y z", "vt u v" and "f p/t/n p/t/n p/t/n ..." (positive indices, 3 or
    more vertices), spaces between, the LF right after the last one, every number exact.
    Returns the start of the first line it does not read (or hi), for the general code of
    :func:`_parse_chunk`: tabs, comments, other counts, numbers left to Python, index 0 or
    negative, other face forms, other keywords. ``st`` (_NSTATE,) int64 is the state
    (rows, triangles, polygons, line number, largest indices) read and updated.

    Kept in a function of their own, apart from the general code, these loops keep their
    values in registers. A line given up half-way has written nothing that the general
    code does not write again (its triangle rows are written again from the same row)."""
    line_no = st[_S_LINE]
    rv = st[_S_V]
    rt = st[_S_VT]
    rn = st[_S_VN]
    ntri = st[_S_TRI]
    npoly = st[_S_POLY]
    mp = st[_S_MP]
    mt = st[_S_MT]
    mn = st[_S_MN]
    tri_end = fp.shape[0]
    while i < hi:
        c0 = _at(b, i)
        if c0 == 118 and i + 2 < hi:  # v
            c1 = _at(b, i + 1)
            j = -1
            if c1 == 32:
                j = i + 2
                k = _V
            elif (c1 == 110 or c1 == 116) and _at(b, i + 2) == 32:
                j = i + 3
                k = _VN if c1 == 110 else _VT
            if j >= 0:
                ncol = 2 if k == _VT else 3
                x = y = z = 0.0
                good = True
                for col in range(ncol):
                    while j < hi and _at(b, j) == 32:
                        j += 1
                    if j >= hi:
                        good = False
                        break
                    v, j, fs = _float_at(b, j, hi, pow10)
                    if fs != 0 or not abs(v) <= MAX_COORDINATE:
                        good = False
                        break
                    if col == 0:
                        x = v
                    elif col == 1:
                        y = v
                    else:
                        z = v
                if good and j < hi and _at(b, j) == 10:
                    if k == _V:
                        pos[rv, 0] = x
                        pos[rv, 1] = y
                        pos[rv, 2] = z
                        rv += 1
                    elif k == _VN:
                        nrm[rn, 0] = x
                        nrm[rn, 1] = y
                        nrm[rn, 2] = z
                        rn += 1
                    else:
                        uv[rt, 0] = x
                        uv[rt, 1] = y
                        rt += 1
                    i = j + 1
                    line_no += 1
                    continue
        elif c0 == 102 and i + 1 < hi and _at(b, i + 1) == 32:  # f
            j = i + 2
            m = 0
            first_tri = ntri
            good = True
            fmp = fmt = fmn = np.int64(-1)
            p0 = t0 = n0 = np.int64(-1)
            p1 = t1 = n1 = np.int64(-1)
            while True:
                while j < hi and _at(b, j) == 32:
                    j += 1
                if j >= hi:
                    good = False
                    break
                if _at(b, j) == 10:
                    break
                p, j, good = _index_at(b, j, hi)
                if not good or j + 1 >= hi or _at(b, j) != 47:
                    good = False
                    break
                t, j, good = _index_at(b, j + 1, hi)
                if not good or j + 1 >= hi or _at(b, j) != 47:
                    good = False
                    break
                q, j, good = _index_at(b, j + 1, hi)
                if not good or j >= hi or not (_at(b, j) == 32 or _at(b, j) == 10):
                    good = False
                    break
                if p <= 0 or t <= 0 or q <= 0:
                    good = False
                    break
                p -= 1
                t -= 1
                q -= 1
                fmp = max(fmp, p)
                fmt = max(fmt, t)
                fmn = max(fmn, q)
                if m == 0:
                    p0, t0, n0 = p, t, q
                elif m >= 2:
                    if ntri >= tri_end:
                        good = False
                        break
                    _fan_triangle(fp, ft, fn, owner, ntri, npoly, p0, t0, n0, p1, t1, n1, p, t, q)
                    ntri += 1
                p1, t1, n1 = p, t, q
                m += 1
            if good and m >= 3:
                mp = max(mp, fmp)
                mt = max(mt, fmt)
                mn = max(mn, fmn)
                npoly += 1
                i = j + 1
                line_no += 1
                continue
            ntri = first_tri
        break
    st[_S_LINE] = line_no
    st[_S_V] = rv
    st[_S_VT] = rt
    st[_S_VN] = rn
    st[_S_TRI] = ntri
    st[_S_POLY] = npoly
    st[_S_MP] = mp
    st[_S_MT] = mt
    st[_S_MN] = mn
    return i


@njit(cache=True, nogil=True)
def _parse_chunk(b, lo, hi, base, pow10, pos, uv, nrm, fp, ft, fn, owner, max_index):
    """Pass 2 over the bytes lo..hi-1 (whole lines), which start at the counts ``base``
    (_NCOUNTS,) of pass 1 (the lines, v / vt / vn rows, triangles and polygons before
    them): the numbers of v / vt / vn lines into their rows of pos, uv, nrm; the face lines
    fanned into triangles, their rows of fp, ft, fn (int32) and owner (their polygon).
    ``max_index`` (3,) gets the largest 0-based index of each stream met.

    Returns (ok, other (K, 4) int64: start byte, end byte, line number and polygons before
    it of the lines left to the general line handler; short (S,) int64: the line numbers of
    faces with fewer than 3 vertices; hard (H, 5) int64: stream (_V / _VT / _VN), row,
    column, start and end byte of the numbers left to Python's float). ok is False when the
    general parser must read the file (the other arrays are then empty)."""
    other = np.empty((16, 4), np.int64)
    short = np.empty((16, 1), np.int64)
    hard = np.empty((16, 5), np.int64)
    n_other = 0
    n_short = 0
    n_hard = 0
    line_no = base[_C_LINES]
    rv = base[_C_V]
    rt = base[_C_VT]
    rn = base[_C_VN]
    ntri = base[_C_TRI]
    tri_end = fp.shape[0]
    npoly = base[_C_POLY]
    mp = np.int64(-1)
    mt = np.int64(-1)
    mn = np.int64(-1)
    ok = True
    st = np.empty(_NSTATE, np.int64)
    i = lo
    while i < hi:
        st[_S_LINE] = line_no
        st[_S_V] = rv
        st[_S_VT] = rt
        st[_S_VN] = rn
        st[_S_TRI] = ntri
        st[_S_POLY] = npoly
        st[_S_MP] = mp
        st[_S_MT] = mt
        st[_S_MN] = mn
        i = _fast_lines(b, i, hi, st, pow10, pos, uv, nrm, fp, ft, fn, owner)
        line_no = st[_S_LINE]
        rv = st[_S_V]
        rt = st[_S_VT]
        rn = st[_S_VN]
        ntri = st[_S_TRI]
        npoly = st[_S_POLY]
        mp = st[_S_MP]
        mt = st[_S_MT]
        mn = st[_S_MN]
        if i >= hi:
            break
        line_start = i
        line_no += 1
        while i < hi and _is_space(b[i]):
            i += 1
        j = i
        while i < hi:
            c = b[i]
            if _is_space(c) or c == 35 or c == 10:
                break
            i += 1
        k = _kind(b, j, i)
        n = hi  # the numbers and indices end at the LF (or a comment)
        if k == _OTHER:
            while i < hi and b[i] != 10:
                i += 1
            other = _grow(other, n_other)
            other[n_other, 0] = line_start
            other[n_other, 1] = i
            other[n_other, 2] = line_no
            other[n_other, 3] = npoly
            n_other += 1
        elif k == _V or k == _VT or k == _VN:
            if k == _V:
                r = rv
                rv += 1
            elif k == _VT:
                r = rt
                rt += 1
            else:
                r = rn
                rn += 1
            nmax = 7 if k == _V else 3
            nmin = 1 if k == _VT else 3
            keep = 2 if k == _VT else 3
            cnt = 0
            while True:
                while i < n and _is_space(b[i]):
                    i += 1
                if i >= n or b[i] == 35 or b[i] == 10:
                    break
                if cnt >= nmax:
                    ok = False
                    break
                tok = i
                v, i, fs = _float_at(b, i, n, pow10)
                if fs == 2:
                    ok = False
                    break
                if fs == 1:
                    hard = _grow(hard, n_hard)
                    hard[n_hard, 0] = k
                    hard[n_hard, 1] = r
                    hard[n_hard, 2] = cnt
                    hard[n_hard, 3] = tok
                    hard[n_hard, 4] = i
                    n_hard += 1
                    v = 0.0
                elif not abs(v) <= MAX_COORDINATE:
                    ok = False
                    break
                if cnt < keep:
                    if k == _V:
                        pos[r, cnt] = v
                    elif k == _VT:
                        uv[r, cnt] = v
                    else:
                        nrm[r, cnt] = v
                cnt += 1
            if not ok or cnt < nmin:
                ok = False
                break
            if k == _VT and cnt == 1:
                uv[r, 1] = 0.0
        elif k == _F:
            nv_before = rv
            nt_before = rt
            nn_before = rn
            m = 0
            form = -1
            first_tri = ntri
            fmp = fmt = fmn = np.int64(-1)  # the face's largest indices
            p0 = t0 = n0 = np.int64(-1)
            p1 = t1 = n1 = np.int64(-1)
            while True:
                while i < n and _is_space(b[i]):
                    i += 1
                if i >= n or b[i] == 35 or b[i] == 10:
                    break
                p, i, ok = _index_at(b, i, n)
                if not ok:
                    break
                t = np.int64(0)
                q = np.int64(0)
                f = 0
                if i < n and b[i] == 47:  # /
                    i += 1
                    if i < n and b[i] == 47:
                        i += 1
                        if i >= n or not (48 <= b[i] <= 57 or b[i] == 45 or b[i] == 43):
                            ok = False  # "1//" with nothing after
                            break
                        q, i, ok = _index_at(b, i, n)
                        f = 2
                    else:
                        if i >= n or not (48 <= b[i] <= 57 or b[i] == 45 or b[i] == 43):
                            ok = False  # "1/" with nothing after
                            break
                        t, i, ok = _index_at(b, i, n)
                        f = 1
                        if ok and i < n and b[i] == 47:
                            i += 1
                            if i >= n or not (48 <= b[i] <= 57 or b[i] == 45 or b[i] == 43):
                                ok = False  # "1/2/"
                                break
                            q, i, ok = _index_at(b, i, n)
                            f = 3
                    if not ok:
                        break
                if i < n and not (_is_space(b[i]) or b[i] == 35 or b[i] == 10):
                    ok = False
                    break
                if form == -1:
                    form = f
                elif f != form:
                    ok = False
                    break
                has_t = f == 1 or f == 3
                has_n = f == 2 or f == 3
                if p == 0 or (has_t and t == 0) or (has_n and q == 0):
                    ok = False
                    break
                # negative indices count back from the elements read so far
                p = p + nv_before if p < 0 else p - 1
                if p < 0:
                    ok = False
                    break
                fmp = max(fmp, p)
                if has_t:
                    t = t + nt_before if t < 0 else t - 1
                    if t < 0:
                        ok = False
                        break
                    fmt = max(fmt, t)
                else:
                    t = -1
                if has_n:
                    q = q + nn_before if q < 0 else q - 1
                    if q < 0:
                        ok = False
                        break
                    fmn = max(fmn, q)
                else:
                    q = -1
                if m == 0:
                    p0, t0, n0 = p, t, q
                elif m >= 2:
                    if ntri >= tri_end:
                        ok = False  # more triangles than pass 1 counted: not expected
                        break
                    _fan_triangle(fp, ft, fn, owner, ntri, npoly, p0, t0, n0, p1, t1, n1, p, t, q)
                    ntri += 1
                p1, t1, n1 = p, t, q
                m += 1
            if not ok:
                break
            if m >= 3:
                # a short face's indices are not checked, by the general parser either
                mp = max(mp, fmp)
                mt = max(mt, fmt)
                mn = max(mn, fmn)
                npoly += 1
            else:
                ntri = first_tri
                short = _grow(short, n_short)
                short[n_short, 0] = line_no
                n_short += 1
        while i < hi and b[i] != 10:  # a comment, or the rest of a line not read
            i += 1
        i += 1  # past the LF
    if ok and (ntri != base[_C_TRI + _NCOUNTS] or npoly != base[_C_POLY + _NCOUNTS]):
        ok = False  # pass 1 counted otherwise: not expected
    max_index[0] = mp
    max_index[1] = mt
    max_index[2] = mn
    if not ok:
        n_other = n_short = n_hard = 0
    return ok, other[:n_other], short[:n_short, 0], hard[:n_hard]


def _run_parts(nthreads: int, nparts: int, work) -> None:
    if nthreads > 1 and nparts > 1:
        with ThreadPoolExecutor(min(nthreads, nparts)) as pool:
            list(pool.map(work, range(nparts)))
    else:
        for c in range(nparts):
            work(c)


#: Below this many bytes a file is read in one piece on one thread (unless ``threads``
#: is given), where starting threads costs more than it gains.
SERIAL_BYTES = 1 << 20


def _pass_one(data, threads: int | None):
    """Pass 1 over data's chunks: (the bytes as a uint8 array, threads, chunks, counts
    (chunks + 1, _NCOUNTS) int64 with a first row of zeros, whether a byte is special)."""
    b = np.frombuffer(data, dtype=np.uint8)
    if threads is None and len(data) < SERIAL_BYTES:
        nthreads, parts = 1, [(0, len(data))]
    else:
        nthreads = threads or thread_count()
        parts = _byte_chunks(data, 4 * nthreads)
    counts = np.zeros((len(parts) + 1, _NCOUNTS), np.int64)
    special = [False] * len(parts)

    def work(c: int) -> None:
        special[c] = _count_chunk(b, parts[c][0], parts[c][1], counts[c + 1])

    _run_parts(nthreads, len(parts), work)
    return b, nthreads, parts, counts, any(special)


def scan_bytes(data, threads: int | None = None) -> FastScan | None:
    """Read the v / vt / vn / f lines of an OBJ file's bytes; None when the general parser
    must read the file (see the module docstring). ``data``: bytes, or a read-only buffer
    of them with ``find``. ``threads``: how many threads parse
    the lines (default: the CPUs of the process, or ``RASTERLAB_THREADS``); any number
    gives the same arrays.

    Pass 1 also tells whether the file has special bytes (not ASCII, NUL, CR, a
    backslash); only then are the bytes checked further (BOM, UTF-8, line ends) and, if
    they change, counted again."""
    if len(data) == 0:
        return None
    b, nthreads, parts, counts, special = _pass_one(data, threads)
    if special:
        raw = data if isinstance(data, bytes) else bytes(data)
        data = _careful(raw)
        if data is None:
            return None
        if data is not raw:  # the BOM dropped or CRLF turned into LF: other positions
            b, nthreads, parts, counts, _ = _pass_one(data, threads)
    # each chunk's bases (the counts before it), then its own counts' end (for the check)
    ends = np.cumsum(counts, axis=0)
    bases = np.concatenate([ends[:-1], ends[1:]], axis=1)
    nv, nt, nn, ntri = (int(ends[-1, c]) for c in (_C_V, _C_VT, _C_VN, _C_TRI))
    pos = np.empty((nv, 3))
    uv = np.empty((nt, 2))
    nrm = np.empty((nn, 3))
    fp = np.empty((ntri, 3), np.int32)
    ft = np.empty((ntri, 3), np.int32)
    fn = np.empty((ntri, 3), np.int32)
    owner = np.empty(ntri, np.int64)
    max_index = np.full((len(parts), 3), -1, np.int64)
    results: list = [None] * len(parts)

    def work(c: int) -> None:
        results[c] = _parse_chunk(b, parts[c][0], parts[c][1], bases[c], _POW10, pos, uv,
                                  nrm, fp, ft, fn, owner, max_index[c])

    _run_parts(nthreads, len(parts), work)
    if not all(r[0] for r in results):
        return None
    top = max_index.max(axis=0)
    if top[0] >= nv or top[1] >= nt or top[2] >= nn:
        return None  # an index out of range: the general parser says which
    if ends[-1, _C_POLY] == 0:
        return None  # no faces: the general parser says so
    targets = {_V: (pos, 3), _VT: (uv, 2), _VN: (nrm, 3)}
    for r in results:
        for kind, row, col, s0, s1 in r[3].tolist():
            v = float(data[s0:s1])
            if not abs(v) <= MAX_COORDINATE:
                return None
            target, keep = targets[kind]
            if col < keep:
                target[row, col] = v
    other = np.concatenate([r[1] for r in results])
    short = np.concatenate([r[2] for r in results])
    return FastScan(pos, uv, nrm, fp, ft, fn, owner, other, short, data)


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
