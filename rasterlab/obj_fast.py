"""The compiled OBJ fast path: one numba pass over the file's bytes.

``scan_bytes(data)`` reads the common case of an OBJ file, the case exporters write, at
hundreds of MB/s, and gives exactly the arrays of the general parser (:mod:`rasterlab.obj`)
or declines. It declines (returns None) for everything it does not fully understand, and
the general parser then reads the file and gives the messages of docs/bad-input.md:

- bytes that are not UTF-8 (so UTF-16 and UTF-32), a NUL, a BOM character other than one
  at the very start (skipped), lone CR line ends, or a backslash anywhere (continuation
  lines); non-ASCII characters are read only in the lines left to the general line handler
  and in comments (anywhere else, a non-ASCII character, even a Unicode space, declines);
- any error: a malformed number or index, ``nan`` / ``inf``, a magnitude above 1e30, a wrong
  count of numbers, index 0, an index out of range, a face that mixes forms;
- face vertices with empty trailing fields (``1/``, ``1//``, ``1/2/``).

Numbers are converted exactly as Python's ``float`` does: a decimal with at most 19
significant digits whose mantissa fits 53 bits and whose decimal exponent is within ±22
is one correctly rounded IEEE multiplication or division of two exact doubles (Clinger's
fast path, as strtod uses it); any other number is handed back to ``float`` by position.

Lines other than ``v``, ``vt``, ``vn``, ``f``, ``fo`` and the silent ``o``, ``g``, ``s``
(``usemtl``, ``mtllib``, unknown keywords) are returned by position for the general
parser's line handler, so their warnings are the same.

This module imports numba at module level; the core imports it only inside
:func:`rasterlab.obj.load_obj` (README "Layout").
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numpy as np
from numba import njit

MAX_COORDINATE = 1e30
_MAX_INDEX_DIGITS = 18

_POW10 = np.array([10.0**k for k in range(23)], dtype=np.float64)

# kernel status codes
OK = 0
DECLINE = 1

# line kinds
_OTHER, _V, _VT, _VN, _F, _SILENT, _EMPTY = 0, 1, 2, 3, 4, 5, 6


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


@njit(cache=True)
def _is_space(c):
    # what str.split() treats as white space in ASCII, less the line ends \n and \r
    return c == 32 or c == 9 or c == 11 or c == 12 or (28 <= c <= 31)


@njit(cache=True)
def _is_end(c):
    # the end of a line's content: LF, CR or the start of a comment
    return c == 10 or c == 13 or c == 35


@njit(cache=True)
def _float_at(b, i, n, pow10):
    """Parse the token at b[i:n] as a plain decimal (``[-+]?(D+.?D*|.D+)([eE][-+]?D+)?``).

    Returns (value, end, status): status 0 exact, 1 well-formed but left to Python's
    ``float`` (more than 18 digits, or a decimal exponent beyond ±22 or a mantissa beyond
    2^53), 2 not a plain decimal (decline)."""
    neg = False
    c = b[i]
    if c == 45 or c == 43:  # - +
        neg = c == 45
        i += 1
    mant = np.int64(0)
    ndig = 0
    while i < n:
        d = np.int64(b[i]) - 48
        if d < 0 or d > 9:
            break
        mant = mant * 10 + d
        ndig += 1
        i += 1
    exp10 = 0
    if i < n and b[i] == 46:  # .
        i += 1
        while i < n:
            d = np.int64(b[i]) - 48
            if d < 0 or d > 9:
                break
            mant = mant * 10 + d
            ndig += 1
            exp10 -= 1
            i += 1
    if ndig == 0:
        return 0.0, i, 2
    if i < n and (b[i] == 101 or b[i] == 69):  # e E
        i += 1
        eneg = False
        if i < n and (b[i] == 45 or b[i] == 43):
            eneg = b[i] == 45
            i += 1
        e = 0
        edig = 0
        while i < n:
            d = np.int64(b[i]) - 48
            if d < 0 or d > 9:
                break
            if e < 100000:
                e = e * 10 + d
            edig += 1
            i += 1
        if edig == 0:
            return 0.0, i, 2
        exp10 += -e if eneg else e
    if i < n and not (_is_space(b[i]) or _is_end(b[i])):
        return 0.0, i, 2
    if ndig > 18:
        return 0.0, i, 1
    if mant == 0:
        v = 0.0
    elif mant > 9007199254740992 or exp10 < -22 or exp10 > 22:
        return 0.0, i, 1
    elif exp10 < 0:
        v = np.float64(mant) / pow10[-exp10]
    else:
        v = np.float64(mant) * pow10[exp10]
    if neg:
        v = -v
    return v, i, 0


@njit(cache=True)
def _index_at(b, i, n):
    """An optionally signed decimal integer at b[i:]: (value, end, ok)."""
    neg = False
    c = b[i]
    if c == 45 or c == 43:
        neg = c == 45
        i += 1
    v = np.int64(0)
    nd = 0
    while i < n and 48 <= b[i] <= 57:
        if nd >= _MAX_INDEX_DIGITS:
            return np.int64(0), i, False
        v = v * 10 + (b[i] - 48)
        nd += 1
        i += 1
    if nd == 0:
        return np.int64(0), i, False
    return (-v if neg else v), i, True


@njit(cache=True)
def _kind(b, j, k):
    """The kind of a line whose keyword is b[j:k]."""
    m = k - j
    if m == 0:
        return _EMPTY
    c0 = b[j]
    if m == 1:
        if c0 == 118:  # v
            return _V
        if c0 == 102:  # f
            return _F
        if c0 == 111 or c0 == 103 or c0 == 115:  # o g s
            return _SILENT
        return _OTHER
    if m == 2:
        c1 = b[j + 1]
        if c0 == 118 and c1 == 116:
            return _VT
        if c0 == 118 and c1 == 110:
            return _VN
        if c0 == 102 and c1 == 111:  # fo
            return _F
    return _OTHER




@njit(cache=True, nogil=True)
def _classify(b, lo, hi, line_start, line_end, start, kind):
    """Pass 1 over physical lines lo..hi-1 (``line_start``/``line_end``: their bytes, the
    line end excluded): each line's kind and where its content starts (after the keyword).
    Only the first bytes of each line are read."""
    for li in range(lo, hi):
        i = line_start[li]
        n = line_end[li]
        while i < n:
            c = b[i]
            if not (c == 32 or c == 9 or c == 11 or c == 12 or (28 <= c <= 31)):
                break
            i += 1
        j = i
        while i < n:
            c = b[i]
            if c == 32 or c == 9 or c == 11 or c == 12 or (28 <= c <= 31) or c == 35:
                break
            i += 1
        kind[li] = _kind(b, j, i)
        start[li] = i


@njit(cache=True, nogil=True)
def _layout(kind):
    """Each v / vt / vn line's row in its stream, and the v, vt, vn lines above every line
    (L, 3); the three totals."""
    nl = kind.shape[0]
    row = np.empty(nl, np.int64)
    before = np.empty((nl, 3), np.int64)
    nv = 0
    nt = 0
    nn = 0
    for li in range(nl):
        k = kind[li]
        before[li, 0] = nv
        before[li, 1] = nt
        before[li, 2] = nn
        row[li] = -1
        if k == _V:
            row[li] = nv
            nv += 1
        elif k == _VT:
            row[li] = nt
            nt += 1
        elif k == _VN:
            row[li] = nn
            nn += 1
    return row, before, nv, nt, nn


# line_status codes of pass 2
_ST_OK, _ST_DECLINE, _ST_HARD, _ST_SHORT, _ST_FACE = 0, 1, 2, 3, 4


@njit(cache=True, nogil=True)
def _parse_lines(b, lo, hi, start, line_end, kind, row, before, pow10, pos, uv, nrm,
                 line_status, max_index):
    """Pass 2 over lines lo..hi-1 (a chunk; chunks run on threads): the numbers of v / vt /
    vn lines into their rows; the face lines fanned into triangles, returned for the chunk
    as (face_pos, face_uv, face_nrm (T, 3) int32, polygon (T,) int64 counted within the
    chunk). ``line_status`` gets a code per line (_ST_*); ``max_index`` (3,) the largest
    0-based index of each stream met."""
    cap = 1024
    fp = np.empty((cap, 3), np.int32)
    ft = np.empty((cap, 3), np.int32)
    fn = np.empty((cap, 3), np.int32)
    owner = np.empty(cap, np.int64)
    ntri = 0
    npoly = 0
    mp = np.int64(-1)
    mt = np.int64(-1)
    mn = np.int64(-1)
    for li in range(lo, hi):
        k = kind[li]
        if k != _V and k != _VT and k != _VN and k != _F:
            continue
        i = start[li]
        n = line_end[li]
        st = _ST_OK
        if k != _F:
            r = row[li]
            nmax = 7 if k == _V else 3
            nmin = 1 if k == _VT else 3
            keep = 2 if k == _VT else 3
            cnt = 0
            while True:
                while i < n and _is_space(b[i]):
                    i += 1
                if i >= n or b[i] == 35:
                    break
                if cnt >= nmax:
                    st = _ST_DECLINE
                    break
                v, i, fs = _float_at(b, i, n, pow10)
                if fs == 2:
                    st = _ST_DECLINE
                    break
                if fs == 1:
                    st = _ST_HARD
                    v = 0.0
                elif not abs(v) <= MAX_COORDINATE:
                    st = _ST_DECLINE
                    break
                if cnt < keep:
                    if k == _V:
                        pos[r, cnt] = v
                    elif k == _VT:
                        uv[r, cnt] = v
                    else:
                        nrm[r, cnt] = v
                cnt += 1
            if st != _ST_DECLINE and cnt < nmin:
                st = _ST_DECLINE
            if st != _ST_DECLINE and k == _VT and cnt == 1:
                uv[r, 1] = 0.0
        else:
            nv_before = before[li, 0]
            nt_before = before[li, 1]
            nn_before = before[li, 2]
            m = 0
            form = -1
            p0 = t0 = n0 = np.int64(-1)
            p1 = t1 = n1 = np.int64(-1)
            while True:
                while i < n and _is_space(b[i]):
                    i += 1
                if i >= n or b[i] == 35:
                    break
                p, i, ok = _index_at(b, i, n)
                if not ok:
                    st = _ST_DECLINE
                    break
                t = np.int64(0)
                q = np.int64(0)
                f = 0
                if i < n and b[i] == 47:  # /
                    i += 1
                    if i < n and b[i] == 47:
                        i += 1
                        if i >= n or not (48 <= b[i] <= 57 or b[i] == 45 or b[i] == 43):
                            st = _ST_DECLINE  # "1//" with nothing after
                            break
                        q, i, ok = _index_at(b, i, n)
                        f = 2
                    else:
                        if i >= n or not (48 <= b[i] <= 57 or b[i] == 45 or b[i] == 43):
                            st = _ST_DECLINE  # "1/" with nothing after
                            break
                        t, i, ok = _index_at(b, i, n)
                        f = 1
                        if ok and i < n and b[i] == 47:
                            i += 1
                            if i >= n or not (48 <= b[i] <= 57 or b[i] == 45 or b[i] == 43):
                                st = _ST_DECLINE  # "1/2/"
                                break
                            q, i, ok = _index_at(b, i, n)
                            f = 3
                    if not ok:
                        st = _ST_DECLINE
                        break
                if i < n and not (_is_space(b[i]) or b[i] == 35):
                    st = _ST_DECLINE
                    break
                if form == -1:
                    form = f
                elif f != form:
                    st = _ST_DECLINE
                    break
                has_t = f == 1 or f == 3
                has_n = f == 2 or f == 3
                if p == 0 or (has_t and t == 0) or (has_n and q == 0):
                    st = _ST_DECLINE
                    break
                # negative indices count back from the elements read so far
                p = p + nv_before if p < 0 else p - 1
                if p < 0:
                    st = _ST_DECLINE
                    break
                mp = max(mp, p)
                if has_t:
                    t = t + nt_before if t < 0 else t - 1
                    if t < 0:
                        st = _ST_DECLINE
                        break
                    mt = max(mt, t)
                else:
                    t = -1
                if has_n:
                    q = q + nn_before if q < 0 else q - 1
                    if q < 0:
                        st = _ST_DECLINE
                        break
                    mn = max(mn, q)
                else:
                    q = -1
                if m == 0:
                    p0, t0, n0 = p, t, q
                elif m >= 2:
                    if ntri >= fp.shape[0]:
                        cap = 2 * fp.shape[0]
                        fp2 = np.empty((cap, 3), np.int32)
                        fp2[:ntri] = fp[:ntri]
                        fp = fp2
                        ft2 = np.empty((cap, 3), np.int32)
                        ft2[:ntri] = ft[:ntri]
                        ft = ft2
                        fn2 = np.empty((cap, 3), np.int32)
                        fn2[:ntri] = fn[:ntri]
                        fn = fn2
                        ow2 = np.empty(cap, np.int64)
                        ow2[:ntri] = owner[:ntri]
                        owner = ow2
                    fp[ntri, 0] = p0
                    fp[ntri, 1] = p1
                    fp[ntri, 2] = p
                    ft[ntri, 0] = t0
                    ft[ntri, 1] = t1
                    ft[ntri, 2] = t
                    fn[ntri, 0] = n0
                    fn[ntri, 1] = n1
                    fn[ntri, 2] = q
                    owner[ntri] = npoly
                    ntri += 1
                p1, t1, n1 = p, t, q
                m += 1
            if st == _ST_OK:
                if m >= 3:
                    st = _ST_FACE
                    npoly += 1
                else:
                    st = _ST_SHORT
                    # a short face's triangles were not made (m < 3); its indices are
                    # not checked by the general parser either
        line_status[li] = st
    max_index[0] = mp
    max_index[1] = mt
    max_index[2] = mn
    return fp[:ntri], ft[:ntri], fn[:ntri], owner[:ntri]


def _chunks(nlines: int, parts: int) -> list[tuple[int, int]]:
    bounds = np.linspace(0, nlines, parts + 1).astype(np.int64)
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


def _run_parts(nthreads: int, nparts: int, work) -> None:
    if nthreads > 1 and nparts > 1:
        with ThreadPoolExecutor(nthreads) as pool:
            list(pool.map(work, range(nparts)))
    else:
        for c in range(nparts):
            work(c)


def _threads() -> int:
    env = os.environ.get("RASTERLAB_THREADS", "")
    if env.strip().isdigit() and int(env) > 0:
        return int(env)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def scan_bytes(data: bytes, threads: int | None = None) -> FastScan | None:
    """Read the v / vt / vn / f lines of an OBJ file's bytes; None when the general parser
    must read the file (see the module docstring). ``threads``: how many threads parse the
    lines (default: the CPUs of the process, or ``RASTERLAB_THREADS``); any number gives
    the same arrays."""
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]  # a UTF-8 BOM
    if not data or b"\\" in data or b"\x00" in data:
        return None
    if not data.isascii():  # UTF-8 names and comments: read, if the file is valid UTF-8
        if b"\xef\xbb\xbf" in data:
            return None  # BOM characters inside: the general parser drops them
        try:
            data.decode("utf-8")
        except UnicodeDecodeError:
            return None
    if b"\r" in data:
        if data.count(b"\r") != data.count(b"\r\n"):
            return None  # CR line ends: the general parser reads them
        data = data.replace(b"\r\n", b"\n")  # the same lines, the same numbers
    b = np.frombuffer(data, dtype=np.uint8)
    nlines = data.count(b"\n") + 1
    line_end = np.empty(nlines, np.int64)
    line_end[:-1] = np.flatnonzero(b == 10)
    line_end[-1] = b.size
    line_start = np.empty(nlines, np.int64)
    line_start[0] = 0
    line_start[1:] = line_end[:-1] + 1
    start = np.empty(nlines, np.int64)
    kind = np.empty(nlines, np.uint8)
    nthreads = threads or _threads()
    parts = _chunks(nlines, 4 * nthreads)
    _run_parts(nthreads, len(parts), lambda c: _classify(
        b, parts[c][0], parts[c][1], line_start, line_end, start, kind))
    row, before, nv, nt, nn = _layout(kind)
    pos = np.empty((nv, 3))
    uv = np.empty((nt, 2))
    nrm = np.empty((nn, 3))
    line_status = np.zeros(nlines, np.uint8)
    max_index = np.full((len(parts), 3), -1, np.int64)
    faces: list = [None] * len(parts)

    def work(c: int) -> None:
        faces[c] = _parse_lines(b, parts[c][0], parts[c][1], start, line_end, kind, row,
                                before, _POW10, pos, uv, nrm, line_status, max_index[c])

    _run_parts(nthreads, len(parts), work)
    if (line_status == _ST_DECLINE).any():
        return None
    top = max_index.max(axis=0)
    if top[0] >= nv or top[1] >= nt or top[2] >= nn:
        return None  # an index out of range: the general parser says which
    npoly = [int(np.count_nonzero(line_status[lo:hi] == _ST_FACE)) for lo, hi in parts]
    if sum(npoly) == 0:
        return None  # no faces: the general parser says so
    poly_first = np.cumsum([0] + npoly[:-1])
    fp = np.concatenate([f[0] for f in faces])
    ft = np.concatenate([f[1] for f in faces])
    fn = np.concatenate([f[2] for f in faces])
    owner = np.concatenate([f[3] + poly_first[c] for c, f in enumerate(faces)])
    for li in np.flatnonzero(line_status == _ST_HARD).tolist():
        target, keep = {_V: (pos, 3), _VT: (uv, 2), _VN: (nrm, 3)}[int(kind[li])]
        body = data[int(start[li]):int(line_end[li])].split(b"#", 1)[0]
        for col, tok in enumerate(body.decode("utf-8").split()):
            v = float(tok)
            if not abs(v) <= MAX_COORDINATE:
                return None
            if col < keep:
                target[int(row[li]), col] = v
    other_li = np.flatnonzero(kind == _OTHER)
    other = np.empty((len(other_li), 4), np.int64)
    if len(other_li):
        polys_before = np.cumsum(line_status == _ST_FACE) - (line_status == _ST_FACE)
        other[:, 0] = line_start[other_li]
        other[:, 1] = line_end[other_li]
        other[:, 2] = other_li + 1
        other[:, 3] = polys_before[other_li]
    short = np.flatnonzero(line_status == _ST_SHORT) + 1
    return FastScan(pos, uv, nrm, fp, ft, fn, owner, other, short, data)
