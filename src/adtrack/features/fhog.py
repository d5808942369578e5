"""Felzenszwalb HOG as Piotr Dollar's toolbox computes ``fhog(single(I), binSize, nOrients)``.

A port of ``gradientMag`` (full orientation, max over colour channels) + ``gradHist`` (softBin = -1:
nearest orientation bin, bilinear spatial interpolation, 8/7 boundary correction) + the FHOG
normalisation of ``channels/private/gradientMex.cpp`` (toolbox 3.30). The arithmetic is float32 and
follows the C code's order of operations, its acos lookup table and its border handling.

The MEX takes the gradient norm with the SSE estimates ``rsqrtps``/``rcpps`` (relative error
<= 1.5 * 2^-12), whose bits differ between CPU vendors. Here they are Intel's on every CPU (the
published results' machines): a bit-exact software model, or the instruction itself where it was
proved equal to the model (:mod:`.sse_approx`). ``approx_rsqrt=False`` takes the exact norm instead
(a named departure; differences to the MEX are then ~1e-4).

The histograms are kept in MATLAB's column-major order (flat index ``o*nb + x*hb + y``) and filled
column by column, so every bin adds its terms in the MEX's order; the per-pixel gradient arrays are
row-major. The output is ``[row, col, channel]`` with row = image y.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import BadFrameError
from ..jit import njit
from . import sse_approx

__all__ = [
    "as_planar_float32",
    "fhog",
    "fhog_num_channels",
    "fhog_planar",
    "fhog_stack",
    "sse_rcp",
    "sse_rsqrt",
]

_F32 = np.float32
_PI = _F32(3.14159265)
_ACOS_N = 10000
_ACOS_B = 10
_ACOS_MULT = _F32(10000.0)
_INV_CLAMP = _F32(1e10)
_HALF = _F32(0.5)
_ONE = _F32(1.0)
_ZERO = _F32(0.0)
_EIGHT_SEVENTHS = _F32(8.0) / _F32(7.0)
_TEXTURE_WEIGHT = _F32(0.2357)


def _acos_table() -> np.ndarray:
    """``a[i + n + b] ~= acos(i / n)`` for i in [-n-b, n+b), as gradientMex's ``acosTable``."""
    n, b = _ACOS_N, _ACOS_B
    i = np.arange(-n - b, n + b)
    table = np.empty(i.size, dtype=np.float32)
    table[i < -n] = _PI
    mid = (i >= -n) & (i < n)
    # acos(float) in double, rounded once to float32: numpy's float32 arccos is CPU-dependent (SVML on
    # AVX-512 is up to 2 ulp off, another path elsewhere), the double one rounds to the same floats
    q = (i[mid].astype(np.float32) / np.float32(n)).astype(np.float64)
    table[mid] = np.array([math.acos(v) for v in q.tolist()], dtype=np.float64).astype(np.float32)
    table[i >= n] = 0.0
    cap = _PI - _F32(1e-6)
    low = i < n // 10
    table[low & (table > cap)] = cap
    return table


_ACOS_TABLE = _acos_table()


@njit
def _orientation_bins(acost, n_hist):  # pragma: no cover - numba
    """gradHist's nearest orientation bin (0 past the last, as its wrap-around) of every orientation
    gradientMag can produce: ``acost[i]`` (first half) and ``acost[i] + pi`` (Gy < 0, second half),
    with the same float32 steps as the per-pixel code, tabulated once."""
    o_mult = np.float32(n_hist) / (np.float32(2.0) * _PI)
    n = acost.size
    out = np.empty(2 * n, dtype=np.int32)
    for i in range(n):
        for neg in range(2):
            o = acost[i] + _PI if neg == 1 else acost[i]
            b = np.int32(o * o_mult + _HALF)
            out[neg * n + i] = b if b < n_hist else 0
    return out


_ORIENTATION_BINS: dict[int, np.ndarray] = {}


def _bins_table(n_orients: int) -> np.ndarray:
    """:func:`_orientation_bins` of the 2 * n_orients contrast-sensitive bins, cached."""
    table = _ORIENTATION_BINS.get(n_orients)
    if table is None:
        table = _orientation_bins(_ACOS_TABLE, 2 * n_orients)
        if 2 * n_orients <= 256:  # a table 4x smaller stays in L1 for the per-pixel gather
            table = table.astype(np.uint8)
        _ORIENTATION_BINS[n_orients] = table
    return table


def sse_rsqrt(values: np.ndarray) -> np.ndarray:
    """Element-wise Intel ``rsqrtps`` (the software model: the same bits on every CPU), float32."""
    return sse_approx.rsqrt(values)


def sse_rcp(values: np.ndarray) -> np.ndarray:
    """Element-wise Intel ``rcpps`` (the software model: the same bits on every CPU), float32."""
    return sse_approx.rcp(values)


def _approx_code(approx_rsqrt: bool | None) -> int:
    """The gradient-norm arithmetic: the reference's estimates (None/True) or exact (False)."""
    if approx_rsqrt is None or approx_rsqrt:
        return sse_approx.approx_mode()
    return sse_approx.APPROX_EXACT


def fhog_num_channels(n_orients: int = 9) -> int:
    """Channels returned by :func:`fhog` (the all-zero truncation channel is dropped)."""
    return 3 * n_orients + 4


@njit
def _best_of_three_gradients(planar, bm2, bgx, bgy):
    """:func:`_best_channel_gradients` of a 3-channel image, one pass per row (interior columns)."""
    _, h, w = planar.shape
    for y in range(h):
        yp = max(y - 1, 0)
        yn = min(y + 1, h - 1)
        ry = _HALF if 0 < y < h - 1 else _ONE
        bm = bm2[y]
        bx = bgx[y]
        by = bgy[y]
        r0, r1, r2 = planar[0, y], planar[1, y], planar[2, y]
        p0, p1, p2 = planar[0, yp], planar[1, yp], planar[2, yp]
        n0, n1, n2 = planar[0, yn], planar[1, yn], planar[2, yn]
        for x in range(1, w - 1):
            gx0 = (r0[x + 1] - r0[x - 1]) * _HALF
            gy0 = (n0[x] - p0[x]) * ry
            m0 = gx0 * gx0 + gy0 * gy0
            gx1 = (r1[x + 1] - r1[x - 1]) * _HALF
            gy1 = (n1[x] - p1[x]) * ry
            m1 = gx1 * gx1 + gy1 * gy1
            gx2 = (r2[x + 1] - r2[x - 1]) * _HALF
            gy2 = (n2[x] - p2[x]) * ry
            m2 = gx2 * gx2 + gy2 * gy2
            t1 = m1 > m0
            bmv = m1 if t1 else m0
            bxv = gx1 if t1 else gx0
            byv = gy1 if t1 else gy0
            t2 = m2 > bmv
            bm[x] = m2 if t2 else bmv
            bx[x] = gx2 if t2 else bxv
            by[x] = gy2 if t2 else byv


@njit
def _best_channel_gradients(planar, bm2, bgx, bgy):
    """Per pixel, the (Gx, Gy) of the channel with the largest Gx^2 + Gy^2 (first one on ties).

    Central differences halved, one-sided (not halved) at the borders, as gradientMex ``grad1``.
    The interior loop is branch-free so that LLVM vectorises it; colour images take all three
    channels per pixel in registers (the same comparisons in the same channel order), in
    :func:`_best_of_three_gradients`, which the fHOG kernel calls for them instead.
    """
    d, h, w = planar.shape
    for y in range(h):
        yp = max(y - 1, 0)
        yn = min(y + 1, h - 1)
        ry = _HALF if 0 < y < h - 1 else _ONE
        bm = bm2[y]
        bx = bgx[y]
        by = bgy[y]
        for c in range(d):
            first = c == 0
            for x in range(1, w - 1):
                gxv = (planar[c, y, x + 1] - planar[c, y, x - 1]) * _HALF
                gyv = (planar[c, yn, x] - planar[c, yp, x]) * ry
                m2 = gxv * gxv + gyv * gyv
                take = first | (m2 > bm[x])
                bm[x] = m2 if take else bm[x]
                bx[x] = gxv if take else bx[x]
                by[x] = gyv if take else by[x]


@njit
def _grad_mag(obins, approx, bm2, bgx, bgy, mag, ori, rows, irow, s_inv2):
    """gradientMag from the best channel's squared norm and gradients (H, W) of
    :func:`_best_channel_gradients` and the per-pixel inputs of :func:`_grad_hist`, row-major (H, W):
    ``mag`` = magnitude * ``s_inv2``, ``ori`` = nearest orientation bin of the full orientation in
    [0, 2pi) (``obins``, :func:`_orientation_bins`). ``rows`` (2, W) is float32 scratch, ``irow``
    (W,) int32."""
    h, w = bm2.shape
    inv = rows[0]
    magrow = rows[1]
    sign = np.uint32(0x80000000)
    off = np.int32(_ACOS_N + _ACOS_B)
    n_acos = np.int32(obins.size // 2)
    for y in range(h):
        m2row = bm2[y]
        mrow = mag[y]
        orow = ori[y]
        if approx != 0:
            if approx == 2:
                sse_approx.hardware_rsqrt_into(m2row, inv)
            else:
                sse_approx.rsqrt_into(m2row, inv)
            for x in range(w):
                inv[x] = min(inv[x], _INV_CLAMP)
            if approx == 2:
                sse_approx.hardware_rcp_into(inv, magrow)
            else:
                sse_approx.rcp_into(inv, magrow)
            for x in range(w):
                mrow[x] = magrow[x] * s_inv2
        else:
            for x in range(w):
                iv = min(_ONE / np.float32(math.sqrt(m2row[x])), _INV_CLAMP)
                inv[x] = iv
                mrow[x] = (_ONE / iv) * s_inv2
        gxrow = bgx[y]
        gyrow = bgy[y]
        gy_bits = gyrow.view(np.uint32)
        for x in range(w):
            # the MEX xors in the sign bit of Gy (so -0.0 flips too): a negation, branch-free here;
            # then the acos-table index, truncated toward zero as _mm_cvttps_epi32
            t = gxrow[x] * inv[x] * _ACOS_MULT
            t = -t if (gy_bits[x] & sign) != 0 else t
            irow[x] = np.int32(t) + off + (n_acos if gyrow[x] < _ZERO else np.int32(0))
        for x in range(w):  # the gather on its own: the loop above vectorises
            orow[x] = obins[np.uint32(irow[x])]


@njit
def _grad_hist(mag, ori, hist, h, w, bin_size, n_orients, col0=0):
    """Histograms with softBin = -1 (nearest orientation, bilinear space); flat index o*nb + x*hb + y.
    ``mag`` and ``ori`` (H, >= col0 + W) are the weights and orientation bins of :func:`_grad_mag`, the
    image in columns ``col0`` .. ``col0 + W - 1`` (images side by side); pixels are visited column by
    column as in the MEX, so every bin sums its terms in the MEX's order (unsigned flat offsets: no
    negative-index checks)."""
    hb = h // bin_size
    wb = w // bin_size
    h0 = hb * bin_size
    w0 = wb * bin_size
    nb = wb * hb
    unb = np.uint64(nb)
    uhb = np.uint64(hb)
    uw = np.uint64(mag.shape[1])  # the row pitch
    mflat = mag.reshape(-1)
    oflat = ori.reshape(-1)
    s = np.float32(bin_size)
    s_inv = _ONE / s
    init = (_ZERO + _HALF) * s_inv - _HALF
    xb = init
    half_bin = bin_size // 2
    for x in range(w0):
        has_lf = xb >= _ZERO
        xb0 = int(xb) if has_lf else -1
        has_rt = xb0 < wb - 1
        xd = xb - np.float32(xb0)
        xb = xb + s_inv
        yb = init
        y = 0
        p = np.uint64(col0 + x)
        # leading rows: no top bin
        while y < half_bin:
            yb0 = -1
            yd = yb - np.float32(yb0)
            yb = yb + s_inv
            base = xb0 * hb + yb0
            xyd = xd * yd
            ms1 = yd - xyd
            ms3 = xyd
            mv = mflat[p]
            k = np.uint64(base + 1) + np.uint64(oflat[p]) * unb
            if has_lf:
                hist[k] += ms1 * mv
            if has_rt:
                hist[k + uhb] += ms3 * mv
            y += 1
            p += uw
        # main rows: top and bottom bins
        while True:
            yb0 = int(yb)
            if yb0 >= hb - 1:
                break
            yd = yb - np.float32(yb0)
            yb = yb + s_inv
            base = xb0 * hb + yb0
            xyd = xd * yd
            ms0 = _ONE - xd - yd + xyd
            ms1 = yd - xyd
            ms2 = xd - xyd
            ms3 = xyd
            mv = mflat[p]
            k = np.uint64(base) + np.uint64(oflat[p]) * unb
            if has_lf:
                hist[k] += ms0 * mv
                hist[k + np.uint64(1)] += ms1 * mv
            if has_rt:
                kr = k + uhb
                hist[kr] += ms2 * mv
                hist[kr + np.uint64(1)] += ms3 * mv
            y += 1
            p += uw
        # final rows: no bottom bin
        while y < h0:
            yb0 = int(yb)
            yd = yb - np.float32(yb0)
            yb = yb + s_inv
            base = xb0 * hb + yb0
            xyd = xd * yd
            ms0 = _ONE - xd - yd + xyd
            ms2 = xd - xyd
            mv = mflat[p]
            k = np.uint64(base) + np.uint64(oflat[p]) * unb
            if has_lf:
                hist[k] += ms0 * mv
            if has_rt:
                hist[k + uhb] += ms2 * mv
            y += 1
            p += uw
    # boundary cells only collect 7/8 of an interior cell's weight (corners are scaled twice)
    for o in range(n_orients):
        b = o * nb
        for yy in range(hb):
            hist[b + yy] *= _EIGHT_SEVENTHS
        for xx in range(wb):
            hist[b + xx * hb] *= _EIGHT_SEVENTHS
        for yy in range(hb):
            hist[b + (wb - 1) * hb + yy] *= _EIGHT_SEVENTHS
        for xx in range(wb):
            hist[b + xx * hb + hb - 1] *= _EIGHT_SEVENTHS


@njit
def _norm_matrix(r2, n_orients, hb, wb, bin_size):
    """Inverse 2x2-block norms, padded by one cell (same statement order as hogNormMatrix)."""
    hb1 = hb + 1
    wb1 = wb + 1
    eps = np.float32(1e-4) / np.float32(4.0)
    for _ in range(4):
        eps = eps / np.float32(bin_size)
    nmat = np.zeros(hb1 * wb1, dtype=np.float32)
    n1 = hb1 + 1
    nb = wb * hb
    for o in range(n_orients):
        for x in range(wb):  # row views: LLVM vectorises the column (aliasing ruled out)
            dst = nmat[n1 + x * hb1: n1 + x * hb1 + hb]
            src = r2[o * nb + x * hb: o * nb + x * hb + hb]
            for y in range(hb):
                v = src[y]
                dst[y] += v * v
    # The MEX overwrites N in place, but each entry reads only entries not yet overwritten (itself,
    # the next row, the next column), so a column is computed into a buffer first: the loop then
    # vectorises (exact sqrt and division, the same sums).
    tmp = np.empty(max(hb - 1, 0), dtype=np.float32)
    for x in range(wb - 1):
        k0 = n1 + x * hb1
        a = nmat[k0: k0 + hb]
        b = nmat[k0 + hb1: k0 + hb1 + hb]
        for y in range(hb - 1):
            tmp[y] = _ONE / np.float32(math.sqrt(a[y] + a[y + 1] + b[y] + b[y + 1] + eps))
        for y in range(hb - 1):
            a[y] = tmp[y]
    nmat[0] = nmat[hb1 + 1]
    for y in range(hb1):
        nmat[y] = nmat[hb1 + y]
    nmat[hb1 - 1] = nmat[hb1 + hb1 - 2]
    x = wb1 - 1
    nmat[x * hb1] = nmat[(x - 1) * hb1 + 1]
    for y in range(hb1):
        nmat[x * hb1 + y] = nmat[(x - 1) * hb1 + y]
    nmat[x * hb1 + hb1 - 1] = nmat[(x - 1) * hb1 + hb1 - 2]
    for x in range(wb1):
        nmat[x * hb1] = nmat[x * hb1 + 1]
    for x in range(wb1):
        nmat[x * hb1 + hb1 - 1] = nmat[x * hb1 + hb1 - 2]
    return nmat


@njit
def _normalise_windowed(out, r1, r2, nmat, hb, wb, n_orients, clip, wt):
    """hogChannels of fhog into ``out`` (3*n_orients + 4, wb, hb), every value times the window ``wt``
    (wb, hb; ones for none: ``v * 1`` is ``v``), each product taken on the float32 value, as
    multiplying afterwards: clipped block-normalised sums (type 1) for R1 and R2, texture (type 2)
    for R1. The 4 blocks of cell (x, y) are N[x+1, y+1], N[x+1, y], N[x, y+1], N[x, y] in that
    summation order; texture sums run over orientations in ascending order."""
    n2 = 2 * n_orients
    tex = 3 * n_orients
    r1v = r1.reshape((n2, wb, hb))
    r2v = r2.reshape((n_orients, wb, hb))
    nm = nmat.reshape((wb + 1, hb + 1))
    out[tex:] = _ZERO
    for o in range(n2):
        for x in range(wb):
            rr = r1v[o, x]
            na = nm[x + 1]
            nb_ = nm[x]
            wr = wt[x]
            dst = out[o, x]
            t0 = out[tex, x]
            t1 = out[tex + 1, x]
            t2 = out[tex + 2, x]
            t3 = out[tex + 3, x]
            for y in range(hb):
                rv = rr[y]
                a = min(rv * na[y + 1], clip)
                b = min(rv * na[y], clip)
                c = min(rv * nb_[y + 1], clip)
                e = min(rv * nb_[y], clip)
                v = (((a * _HALF) + b * _HALF) + c * _HALF) + e * _HALF
                dst[y] = v * wr[y]
                t0[y] += a * _TEXTURE_WEIGHT
                t1[y] += b * _TEXTURE_WEIGHT
                t2[y] += c * _TEXTURE_WEIGHT
                t3[y] += e * _TEXTURE_WEIGHT
    for o in range(n_orients):
        for x in range(wb):
            rr = r2v[o, x]
            na = nm[x + 1]
            nb_ = nm[x]
            wr = wt[x]
            dst = out[n2 + o, x]
            for y in range(hb):
                rv = rr[y]
                a = min(rv * na[y + 1], clip)
                b = min(rv * na[y], clip)
                c = min(rv * nb_[y + 1], clip)
                e = min(rv * nb_[y], clip)
                v = (((a * _HALF) + b * _HALF) + c * _HALF) + e * _HALF
                dst[y] = v * wr[y]
    for k in range(4):
        for x in range(wb):
            t = out[tex + k, x]
            wr = wt[x]
            for y in range(hb):
                t[y] = t[y] * wr[y]


@njit
def _deinterleave(img, planar):  # pragma: no cover - numba
    """(H, W, D) -> (D, H, W) float32, one source row at a time (a pure conversion)."""
    h, w, d = img.shape
    if d == 3:
        for y in range(h):
            src = img[y]
            o0, o1, o2 = planar[0, y], planar[1, y], planar[2, y]
            for x in range(w):
                o0[x] = np.float32(src[x, 0])
                o1[x] = np.float32(src[x, 1])
                o2[x] = np.float32(src[x, 2])
        return
    for c in range(d):
        for y in range(h):
            row = planar[c, y]
            for x in range(w):
                row[x] = np.float32(img[y, x, c])


_SIDE_BY_SIDE_MAX_IMAGE = 64  # images up to this wide go side by side (measured: BACF's 200-pixel ones
_SIDE_BY_SIDE_MAX_WIDTH = 2048  # lost more to the copies than they gained), up to this width in all


@njit
def _deinterleave_side_by_side(stack, g0, g1, planar):  # pragma: no cover - numba
    """Images g0 .. g1 - 1 of an (N, H, W, D) stack -> (D, H, (g1 - g0) W) float32: image g0 + k in
    columns k W .. k W + W - 1."""
    _, h, w, d = stack.shape
    for i in range(g0, g1):
        img = stack[i]
        o = (i - g0) * w
        if d == 3:  # each source row read once
            for y in range(h):
                src = img[y]
                o0, o1, o2 = planar[0, y], planar[1, y], planar[2, y]
                for x in range(w):
                    o0[o + x] = np.float32(src[x, 0])
                    o1[o + x] = np.float32(src[x, 1])
                    o2[o + x] = np.float32(src[x, 2])
            continue
        for c in range(d):
            for y in range(h):
                src = img[y]
                dst = planar[c, y]
                for x in range(w):
                    dst[o + x] = np.float32(src[x, c])


@njit
def _image_border_gradients(planar, bm2, bgx, bgy, w):  # pragma: no cover - numba
    """The gradients of every image's first and last column (images side by side in rows of width
    ``n * w``; the gradient kernels fill the interior columns): one-sided within the image, not
    halved, the best channel first on ties."""
    d, h, wide = planar.shape
    for y in range(h):
        yp = max(y - 1, 0)
        yn = min(y + 1, h - 1)
        ry = _HALF if 0 < y < h - 1 else _ONE
        bm = bm2[y]
        bx = bgx[y]
        by = bgy[y]
        for o in range(0, wide, w):
            for xl in (0, w - 1):
                x = o + xl
                xp = o + max(xl - 1, 0)
                xn = o + min(xl + 1, w - 1)
                for c in range(d):
                    gxv = (planar[c, y, xn] - planar[c, y, xp]) * _ONE
                    gyv = (planar[c, yn, x] - planar[c, yp, x]) * ry
                    m2 = gxv * gxv + gyv * gyv
                    if c == 0 or m2 > bm[x]:
                        bm[x] = m2
                        bx[x] = gxv
                        by[x] = gyv


@njit
def _to_planar(arr):
    h, w, d = arr.shape
    out = np.empty((d, h, w), dtype=np.float32)
    _deinterleave(arr, out)
    return out


@njit
def _fhog_stack_kernel(stack, obins, bin_size, n_orients, clip, approx, out, window,
                       cxy=False):  # pragma: no cover - numba
    """fHOG of every (H, W, D) image of ``stack`` into ``out[i]`` ((H // bin, W // bin, 3 * n_orients
    + 4)), multiplied by the float32 ``window`` (H // bin, W // bin) unless it is empty. With ``cxy``,
    ``out[i]`` is (3 * n_orients + 4, W // bin, H // bin) (the histograms' own order: no transpose) and
    ``window`` the (W // bin, H // bin) transposed window, never empty. The stages are called from
    here, one level deep: numba optimises and generates the machine code of a callee once more for
    every level above it."""
    n, h, w, d = stack.shape
    hb = h // bin_size
    wb = w // bin_size
    nbo = hb * wb * n_orients
    n_out = 3 * n_orients + 4
    n2 = 2 * n_orients
    f32 = np.float32
    # Narrow images (a scale filter's 16 to 44-pixel samples) go through the per-pixel stages together,
    # side by side in rows n * w wide that vectorise (then each image's border columns are redone on
    # their own); wider images one at a time (copying them side by side would cost more than it saves).
    # Every image's values are computed as on its own: the same bits either way.
    group = n if w <= _SIDE_BY_SIDE_MAX_IMAGE and w * n <= _SIDE_BY_SIDE_MAX_WIDTH else 1
    wide = group * w
    planar = np.empty((d, h, wide), f32)
    bm2 = np.empty((h, wide), f32)  # the best channel's squared norm and gradients
    bgx = np.empty((h, wide), f32)
    bgy = np.empty((h, wide), f32)
    mag = np.empty((h, wide), f32)
    ori = np.empty((h, wide), np.int32)
    rows = np.empty((2, wide), f32)
    irow = np.empty(wide, np.int32)
    one = group == 1
    r1 = np.empty(2 * nbo, f32)
    r2 = np.empty(nbo, f32)
    chans = np.empty((n_out, wb, hb), f32)
    wt = np.empty((wb, hb), f32)  # the window in the histograms' order (ones for none: v * 1 is v)
    if not cxy:
        for x in range(wb):
            for y in range(hb):
                wt[x, y] = _ONE if window.size == 0 else window[y, x]
    win = window if cxy else wt
    s = np.float32(bin_size)
    for g0 in range(0, n, group):
        g1 = min(g0 + group, n)
        if one:
            _deinterleave(stack[g0], planar)
        else:
            _deinterleave_side_by_side(stack, g0, g1, planar)
        if d == 3:
            _best_of_three_gradients(planar, bm2, bgx, bgy)
        else:
            _best_channel_gradients(planar, bm2, bgx, bgy)
        _image_border_gradients(planar, bm2, bgx, bgy, w)
        _grad_mag(obins, approx, bm2, bgx, bgy, mag, ori, rows, irow, _ONE / s / s)
        for k in range(g1 - g0):
            r1[:] = _ZERO
            _grad_hist(mag, ori, r1, h, w, bin_size, n2, k * w)
            for j in range(nbo):
                r2[j] = r1[j] + r1[j + nbo]
            nmat = _norm_matrix(r2, n_orients, hb, wb, bin_size)
            res = out[g0 + k]
            _normalise_windowed(res if cxy else chans, r1, r2, nmat, hb, wb, n_orients, clip, win)
            if cxy:
                continue
            # x outer: the reads chans[:, x, y] walk along cached lines (y outer took a new line per read)
            for x in range(wb):
                for y in range(hb):
                    dst = res[y, x]
                    for ch in range(n_out):
                        dst[ch] = chans[ch, x, y]


def fhog_stack(
    stack: np.ndarray,
    cell_size: int = 4,
    n_orients: int = 9,
    clip: float = 0.2,
    *,
    approx_rsqrt: bool | None = None,
    out: np.ndarray | None = None,
    window: np.ndarray | None = None,
    layout: str = "yxc",
) -> np.ndarray:
    """:func:`fhog` of each image of an (N, H, W, D) uint8 or float32 stack in one compiled call.

    Returns (or fills ``out``) ``(N, H // cell_size, W // cell_size, 3 * n_orients + 4)`` float32,
    identical to calling :func:`fhog` on every ``stack[i]``, times ``window`` ((H // cell_size,
    W // cell_size) float32, the same float32 products as ``feat * window[:, :, None]``) if given.
    Values must be finite (not checked).

    ``layout="cxy"`` keeps the histograms' own memory order, (N, C, W // cell_size, H // cell_size),
    which saves the transpose to channels-last: ``out`` (if given) has that shape, and the result is
    the same values as a (N, H // cell_size, W // cell_size, C) strided view of it (FFTs take it as is).
    """
    if layout not in ("yxc", "cxy"):
        raise ValueError(f"fhog_stack layout must be 'yxc' or 'cxy', got {layout!r}")
    cxy = layout == "cxy"
    arr = np.asarray(stack)
    if arr.ndim != 4 or arr.shape[3] < 1 or arr.shape[1] < 2 or arr.shape[2] < 2:
        raise BadFrameError(f"fhog_stack needs an (N, H, W, C) stack of images >= 2x2, got {arr.shape}")
    if arr.dtype not in (np.uint8, np.float32):
        raise BadFrameError(f"fhog_stack input has unsupported dtype {arr.dtype}; expected uint8 or float32")
    if int(cell_size) != cell_size or cell_size < 1:
        raise BadFrameError(f"fhog cell_size must be a positive integer, got {cell_size!r}")
    cell = int(cell_size)
    shape = (arr.shape[0], arr.shape[1] // cell, arr.shape[2] // cell, fhog_num_channels(int(n_orients)))
    mem_shape = (shape[0], shape[3], shape[2], shape[1]) if cxy else shape
    if out is None:
        out = np.empty(mem_shape, dtype=np.float32)
    elif out.shape != mem_shape or out.dtype != np.float32 or not out.flags.c_contiguous:
        raise BadFrameError(f"fhog_stack out has shape {out.shape} {out.dtype}, expected C-contiguous "
                            f"{mem_shape} float32")
    view = out.transpose(0, 3, 2, 1) if cxy else out
    if shape[1] == 0 or shape[2] == 0 or shape[0] == 0:
        out[...] = 0.0
        return view
    if window is None:
        win = np.ones(shape[2:0:-1], dtype=np.float32) if cxy else np.empty((0, 0), dtype=np.float32)
    else:
        win = np.ascontiguousarray(window, dtype=np.float32)
        if win.shape != shape[1:3]:
            raise BadFrameError(f"fhog_stack window has shape {win.shape}, expected {shape[1:3]}")
        if cxy:
            win = np.ascontiguousarray(win.T)
    approx = _approx_code(approx_rsqrt)
    n_or = int(n_orients)
    table = _bins_table(n_or)
    _fhog_stack_kernel(np.ascontiguousarray(arr), table, cell, n_or, np.float32(clip), approx, out, win, cxy)
    return view


def as_planar_float32(patch: np.ndarray) -> np.ndarray:
    """Validate an HxW / HxWxC patch (uint8 or float, values 0..255) and return it as (C, H, W) float32."""
    arr = np.asarray(patch)
    if arr.ndim == 2:
        arr = arr[:, :, None]
    if arr.ndim != 3 or arr.shape[2] < 1:
        raise BadFrameError(f"feature input has shape {arr.shape}; expected HxW or HxWxC")
    if not (arr.dtype == np.uint8 or np.issubdtype(arr.dtype, np.floating)):
        raise BadFrameError(f"feature input has unsupported dtype {arr.dtype}; expected uint8 or float")
    if arr.shape[0] < 2 or arr.shape[1] < 2:
        raise BadFrameError(f"feature input is {arr.shape[0]}x{arr.shape[1]}; it must be at least 2x2")
    if arr.dtype in (np.uint8, np.float32, np.float64):
        planar = _to_planar(np.ascontiguousarray(arr))
    else:
        planar = np.ascontiguousarray(np.moveaxis(arr, 2, 0), dtype=np.float32)
    if arr.dtype != np.uint8 and not np.isfinite(planar).all():
        raise BadFrameError("feature input contains NaN or inf values")
    return planar


def fhog(
    patch: np.ndarray,
    cell_size: int = 4,
    n_orients: int = 9,
    clip: float = 0.2,
    *,
    approx_rsqrt: bool | None = None,
) -> np.ndarray:
    """FHOG of a HxW or HxWxC patch with values in 0..255 (uint8 or float), like ``fhog(single(I))``.

    Returns ``(H // cell_size, W // cell_size, 3 * n_orients + 4)`` float32: 2*n_orients
    contrast-sensitive, n_orients contrast-insensitive and 4 texture channels (31 for n_orients=9).
    ``approx_rsqrt`` selects the MEX's SSE rsqrt/rcp gradient norm (None or True, Intel's bits) or an
    exact one (False).
    """
    if int(cell_size) != cell_size or cell_size < 1:
        raise BadFrameError(f"fhog cell_size must be a positive integer, got {cell_size!r}")
    if int(n_orients) != n_orients or n_orients < 1:
        raise BadFrameError(f"fhog n_orients must be a positive integer, got {n_orients!r}")
    arr = np.asarray(patch)
    if arr.dtype == np.uint8 and arr.ndim == 3 and arr.shape[0] >= 2 and arr.shape[1] >= 2:
        # a stack of one: the scale filter's batched kernel (one compiled signature fewer on a first
        # run), the same bits as fhog_planar
        return fhog_stack(np.ascontiguousarray(arr)[None], int(cell_size), int(n_orients), float(clip),
                          approx_rsqrt=approx_rsqrt)[0]
    planar = as_planar_float32(arr)
    return fhog_planar(planar, int(cell_size), int(n_orients), float(clip), approx_rsqrt=approx_rsqrt)


def fhog_planar(
    planar: np.ndarray,
    cell_size: int,
    n_orients: int = 9,
    clip: float = 0.2,
    *,
    approx_rsqrt: bool | None = None,
) -> np.ndarray:
    """:func:`fhog` on an already validated, contiguous (C, H, W) float32 image (no checks)."""
    h, w = planar.shape[1:]
    hb, wb = h // cell_size, w // cell_size
    if hb == 0 or wb == 0:
        return np.zeros((hb, wb, fhog_num_channels(n_orients)), dtype=np.float32)
    # as a stack of one channels-last image: fhog_stack's kernel, one fewer to compile
    return fhog_stack(np.ascontiguousarray(planar.transpose(1, 2, 0))[None], cell_size, n_orients, clip,
                      approx_rsqrt=approx_rsqrt)[0]
