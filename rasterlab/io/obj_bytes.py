"""The bytes of an OBJ file as the compiled fast path (:mod:`rasterlab.io.obj_fast`) reads
them: 8 bytes at a time in one uint64 (SWAR) for pass 1's byte tests, a number or an index
at a position, a line's kind, and the file cut into chunks of whole lines.

Numbers are converted exactly as Python's ``float`` does: a decimal with at most 19
significant digits whose mantissa fits 53 bits and whose decimal exponent is within ±22
is one correctly rounded IEEE multiplication or division of two exact doubles (Clinger's
fast path, as strtod uses it); any other number is handed back to ``float`` by position.

Imports numba at module level: only :mod:`rasterlab.io.obj_fast` imports it.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import intrinsic

from rasterlab.kernel_cache import ship

# line kinds
_OTHER, _V, _VT, _VN, _F, _SILENT, _EMPTY = 0, 1, 2, 3, 4, 5, 6

_MAX_INDEX_DIGITS = 18


_POW10 = np.array([10.0**k for k in range(23)], dtype=np.float64)


# 8 bytes in one uint64 (SWAR), byte 0 the lowest: the constants of pass 1's byte tests
_ONES = np.uint64(0x0101010101010101)


_HIGH = np.uint64(0x8080808080808080)


_LOW7 = np.uint64(0x7F7F7F7F7F7F7F7F)


_SPACES = np.uint64(0x2020202020202020)  # ' '


_LFS = np.uint64(0x0A0A0A0A0A0A0A0A)  # '\n'


_HASHES = np.uint64(0x2323232323232323)  # '#'


_BACKSLASHES = np.uint64(0x5C5C5C5C5C5C5C5C)  # '\\'


_U7 = np.uint64(7)


_U8 = np.uint64(8)


_U56 = np.uint64(56)


_U63 = np.uint64(63)


_U0 = np.uint64(0)


_FIRST_HIGH = np.uint64(0x80)  # the high bit of byte 0


@intrinsic
def _load8(typingctx, arr, i):
    """The 8 bytes arr[i:i + 8] of a uint8 array as one uint64 (little-endian: arr[i] the
    lowest byte), by one unaligned load; the caller ensures i + 8 <= len(arr)."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.uint8
            and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        idx = context.cast(builder, args[1], signature.args[1], types.intp)
        ptr = builder.gep(ary.data, [idx])
        u64 = context.get_value_type(types.uint64)
        return builder.load(builder.bitcast(ptr, u64.as_pointer()), align=1)

    return types.uint64(arr, i), codegen


@intrinsic
def _at(typingctx, arr, i):
    """arr[i] of a uint8 array without numba's handling of negative indices (a compare
    and a select at every access): the callers' indices are never negative."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.uint8
            and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        idx = context.cast(builder, args[1], signature.args[1], types.intp)
        return builder.load(builder.gep(ary.data, [idx]))

    return types.uint8(arr, i), codegen


@njit(cache=True, inline="always")
def _has_zero_byte(x):
    """Whether one of the 8 bytes of x (uint64) is 0 (a borrow reaches a byte's high bit
    only from a zero byte below it, so the answer is exact though the marks are not)."""
    return ((x - _ONES) & ~x & _HIGH) != _U0


@njit(cache=True, inline="always")
def _has_control(x):
    """Whether one of the 8 bytes of x (uint64) is below 0x20 (LF, tab and the other white
    space but ' ', NUL): exact as a yes or no, like :func:`_has_zero_byte`."""
    return ((x - _SPACES) & ~x & _HIGH) != _U0


@njit(cache=True, inline="always")
def _token_starts(w, in_token):
    """For 8 bytes w (uint64) none of which is below 0x20 or '#': (how many tokens start
    in them, whether the last byte is in a token); a token is a run of bytes other than
    ' ', ``in_token`` tells whether the byte before w's first one was in a token."""
    x = w ^ _SPACES  # ' ' -> 0
    nz = (((x & _LOW7) + _LOW7) | x) & _HIGH  # the high bit of each byte that is not ' '
    before = (nz << _U8) | (_FIRST_HIGH if in_token else _U0)
    starts = (nz & ~before) >> _U7  # 1 in each byte where a token starts
    return np.int64((starts * _ONES) >> _U56), (nz >> _U63) != _U0


#: 1 for the bytes that send a file to :func:`scan_bytes`' careful checks: not ASCII,
#: NUL, CR, a backslash
_SPECIAL = np.array([int(c >= 128 or c in (0, 13, 92)) for c in range(256)], np.uint8)


@njit(cache=True, inline="always")
def _is_special(c):
    """Whether byte c (uint8) is special (:data:`_SPECIAL`), by one look-up."""
    return _SPECIAL[c] != 0


@njit(cache=True, inline="always")
def _is_space(c):
    # what str.split() treats as white space in ASCII, less the line ends \n and \r
    return c == 32 or c == 9 or c == 11 or c == 12 or (28 <= c <= 31)


@njit(cache=True, inline="always")
def _is_end(c):
    # the end of a line's content: LF, CR or the start of a comment
    return c == 10 or c == 13 or c == 35


@njit(cache=True, inline="always")
def _float_at(b, i, n, pow10):
    """Parse the token at _at(b, i:n) as a plain decimal (``[-+]?(D+.?D*|.D+)([eE][-+]?D+)?``).

    Returns (value, end, status): status 0 exact, 1 well-formed but left to Python's
    ``float`` (more than 18 digits, or a decimal exponent beyond ±22 or a mantissa beyond
    2^53), 2 not a plain decimal (decline)."""
    neg = False
    c = _at(b, i)
    if c == 45 or c == 43:  # - +
        neg = c == 45
        i += 1
    mant = np.int64(0)
    ndig = 0
    while i < n:
        d = np.int64(_at(b, i)) - 48
        if d < 0 or d > 9:
            break
        mant = mant * 10 + d
        ndig += 1
        i += 1
    exp10 = 0
    if i < n and _at(b, i) == 46:  # .
        i += 1
        while i < n:
            d = np.int64(_at(b, i)) - 48
            if d < 0 or d > 9:
                break
            mant = mant * 10 + d
            ndig += 1
            exp10 -= 1
            i += 1
    if ndig == 0:
        return 0.0, i, 2
    if i < n and (_at(b, i) == 101 or _at(b, i) == 69):  # e E
        i += 1
        eneg = False
        if i < n and (_at(b, i) == 45 or _at(b, i) == 43):
            eneg = _at(b, i) == 45
            i += 1
        e = 0
        edig = 0
        while i < n:
            d = np.int64(_at(b, i)) - 48
            if d < 0 or d > 9:
                break
            if e < 100000:
                e = e * 10 + d
            edig += 1
            i += 1
        if edig == 0:
            return 0.0, i, 2
        exp10 += -e if eneg else e
    if i < n and not (_is_space(_at(b, i)) or _is_end(_at(b, i))):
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


@njit(cache=True, inline="always")
def _index_at(b, i, n):
    """An optionally signed decimal integer at _at(b, i:): (value, end, ok)."""
    neg = False
    c = _at(b, i)
    if c == 45 or c == 43:
        neg = c == 45
        i += 1
    v = np.int64(0)
    nd = 0
    while i < n and 48 <= _at(b, i) <= 57:
        if nd >= _MAX_INDEX_DIGITS:
            return np.int64(0), i, False
        v = v * 10 + (_at(b, i) - 48)
        nd += 1
        i += 1
    if nd == 0:
        return np.int64(0), i, False
    return (-v if neg else v), i, True


@njit(cache=True, inline="always")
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


def _byte_chunks(data: bytes, parts: int) -> list[tuple[int, int]]:
    """``parts`` ranges of about equal size covering data, each made of whole lines."""
    n = len(data)
    cuts = [0]
    for k in range(1, parts):
        at = data.find(b"\n", k * n // parts) + 1
        if at <= 0:
            break
        if at > cuts[-1] and at < n:
            cuts.append(at)
    cuts.append(n)
    return [(a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True) if b > a]


def _careful(data: bytes) -> bytes | None:
    """The checks of a file with special bytes (:func:`_is_special`): its bytes to read
    (without a leading UTF-8 BOM, CRLF turned into LF), or None for the general parser."""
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
    return data


ship(globals())  # kernels compiled at install time first (rasterlab.kernel_cache)
