"""The element pass (numba): one explicit step's element math over blocks of tets.

Bulk viscosity (LS-DYNA's form, defaults Q1 = 0.06, Q2 = 1.5; fem.bulk_viscosity_*): in
compression only (tr D < 0), q = rho l (Q2 l (tr D)^2 - Q1 c tr D), added to the pressure in the
nodal forces (not to the stored stress); its work -q tr D V dt is booked as ``viscous`` energy.
It widens compressive fronts over a few elements and damps the ringing behind them. With it the
stable step is l / (Q + sqrt(Q^2 + c^2)), Q = Q1 c + Q2 l |tr D| in compression, 0 otherwise.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


#: numba options of every FEM kernel: the NumPy error model lets LLVM vectorise divisions;
#: fastmath without 'nnan'/'ninf' so that NaN checks stay meaningful.
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
KERNEL_OPTIONS = dict(cache=True, fastmath=FASTMATH, error_model="numpy")
#: the same without 'reassoc', for the kernels' sums: with it LLVM may split a sum into partial
#: sums, and code numba compiles fresh and code it loads from its cache are not optimised alike
#: (numba issue 10617), so energies differed in the last bits between the two (a resumed run
#: against an uninterrupted one)
ORDERED_OPTIONS = dict(cache=True, fastmath=FASTMATH - {"reassoc"}, error_model="numpy")

#: elements gathered per block in the element pass (>= 16 vectorises, 8 only unrolls)
BLOCK = 32

#: columns of the per-chunk output of :func:`element_pass`
OUT_INTERNAL_WORK, OUT_PLASTIC_WORK, OUT_VISCOUS_WORK, OUT_MIN_DT, OUT_MIN_VOLUME_RATIO = range(5)
N_ELEMENT_OUT = 5


def chunk_bounds(n: int, chunks: int) -> np.ndarray:
    """Split range(n) into ``chunks`` contiguous pieces, block-aligned (chunks+1 bounds)."""
    blocks = -(-n // BLOCK)
    per = -(-blocks // max(chunks, 1))
    return np.minimum(np.arange(chunks + 1, dtype=np.int64) * per * BLOCK, n)


# --------------------------------------------------------------------------------------------
# The element pass (numba)
# --------------------------------------------------------------------------------------------

# rows of the per-chunk scratch array of the element pass, one row of BLOCK lanes per quantity.
# One 1-D array indexed row * BLOCK + lane, with a fixed trip count, lets LLVM prove that rows do
# not overlap, so the element loop vectorises; separate arrays need alias checks the vectoriser
# gives up on, and min() reductions and log() block it too (hence the reductions in the scatter
# loop and the rate-form pressure).
R_X, R_V, R_SIG, R_EP, R_VOL0, R_PN, R_F = 0, 12, 24, 30, 31, 32, 33
R_DT, R_RATIO, R_MASK, R_RHO, R_W = 45, 46, 47, 48, 49
N_ROWS = 52
#: unsigned index constants: mixing np.uintp with a signed int gives a float in numba
ONE, TWO, THREE = np.uintp(1), np.uintp(2), np.uintp(3)


@njit(**KERNEL_OPTIONS)
def element_block(S, hd, dt_prev, K, G, rho, yield_stress, hardening, q1, q2, nodal_weight):
    """The element math of one gathered block (rows R_*): kinematics, stress update, bulk
    viscosity, stable step, nodal forces. Branch-free over the lanes, so that it vectorises; a
    function of its own, so that LLVM sees S as the only array and keeps the loop's constants in
    registers (inlined into the element pass, it does not). Returns the block's
    (stress work, plastic work, viscous work), padded lanes (mask 0) excluded."""
    M = K + 4.0 * G / 3.0
    two_g_dt = 2.0 * G * dt_prev
    k_dt = K * dt_prev
    for lane in range(BLOCK):
        # mid-step geometry -> velocity gradient L = sum_a v_a (x) grad N_a
        vx0 = S[(R_V + 0) * BLOCK + lane]
        vy0 = S[(R_V + 1) * BLOCK + lane]
        vz0 = S[(R_V + 2) * BLOCK + lane]
        d1x = S[(R_V + 3) * BLOCK + lane] - vx0
        d1y = S[(R_V + 4) * BLOCK + lane] - vy0
        d1z = S[(R_V + 5) * BLOCK + lane] - vz0
        d2x = S[(R_V + 6) * BLOCK + lane] - vx0
        d2y = S[(R_V + 7) * BLOCK + lane] - vy0
        d2z = S[(R_V + 8) * BLOCK + lane] - vz0
        d3x = S[(R_V + 9) * BLOCK + lane] - vx0
        d3y = S[(R_V + 10) * BLOCK + lane] - vy0
        d3z = S[(R_V + 11) * BLOCK + lane] - vz0
        # current edges b_k = x_k - x_0 at x^n; mid-step edges a_k = b_k - dt/2 d_k
        px0 = S[(R_X + 0) * BLOCK + lane]
        py0 = S[(R_X + 1) * BLOCK + lane]
        pz0 = S[(R_X + 2) * BLOCK + lane]
        b1x = S[(R_X + 3) * BLOCK + lane] - px0
        b1y = S[(R_X + 4) * BLOCK + lane] - py0
        b1z = S[(R_X + 5) * BLOCK + lane] - pz0
        b2x = S[(R_X + 6) * BLOCK + lane] - px0
        b2y = S[(R_X + 7) * BLOCK + lane] - py0
        b2z = S[(R_X + 8) * BLOCK + lane] - pz0
        b3x = S[(R_X + 9) * BLOCK + lane] - px0
        b3y = S[(R_X + 10) * BLOCK + lane] - py0
        b3z = S[(R_X + 11) * BLOCK + lane] - pz0
        a1x = b1x - hd * d1x
        a1y = b1y - hd * d1y
        a1z = b1z - hd * d1z
        a2x = b2x - hd * d2x
        a2y = b2y - hd * d2y
        a2z = b2z - hd * d2z
        a3x = b3x - hd * d3x
        a3y = b3y - hd * d3y
        a3z = b3z - hd * d3z
        c1x = a2y * a3z - a2z * a3y
        c1y = a2z * a3x - a2x * a3z
        c1z = a2x * a3y - a2y * a3x
        c2x = a3y * a1z - a3z * a1y
        c2y = a3z * a1x - a3x * a1z
        c2z = a3x * a1y - a3y * a1x
        c3x = a1y * a2z - a1z * a2y
        c3y = a1z * a2x - a1x * a2z
        c3z = a1x * a2y - a1y * a2x
        det_m = a1x * c1x + a1y * c1y + a1z * c1z
        inv_m = 1.0 / det_m
        lxx = (d1x * c1x + d2x * c2x + d3x * c3x) * inv_m
        lxy = (d1x * c1y + d2x * c2y + d3x * c3y) * inv_m
        lxz = (d1x * c1z + d2x * c2z + d3x * c3z) * inv_m
        lyx = (d1y * c1x + d2y * c2x + d3y * c3x) * inv_m
        lyy = (d1y * c1y + d2y * c2y + d3y * c3y) * inv_m
        lyz = (d1y * c1z + d2y * c2z + d3y * c3z) * inv_m
        lzx = (d1z * c1x + d2z * c2x + d3z * c3x) * inv_m
        lzy = (d1z * c1y + d2z * c2y + d3z * c3y) * inv_m
        lzz = (d1z * c1z + d2z * c2z + d3z * c3z) * inv_m
        vol_mid = det_m / 6.0
        # current geometry x^n -> gradients for the force, volume, length
        e1x = b2y * b3z - b2z * b3y
        e1y = b2z * b3x - b2x * b3z
        e1z = b2x * b3y - b2y * b3x
        e2x = b3y * b1z - b3z * b1y
        e2y = b3z * b1x - b3x * b1z
        e2z = b3x * b1y - b3y * b1x
        e3x = b1y * b2z - b1z * b2y
        e3y = b1z * b2x - b1x * b2z
        e3z = b1x * b2y - b1y * b2x
        det_n = b1x * e1x + b1y * e1y + b1z * e1z
        vol = det_n / 6.0
        inv_n = 1.0 / det_n
        g1x = e1x * inv_n
        g1y = e1y * inv_n
        g1z = e1z * inv_n
        g2x = e2x * inv_n
        g2y = e2y * inv_n
        g2z = e2z * inv_n
        g3x = e3x * inv_n
        g3y = e3y * inv_n
        g3z = e3z * inv_n
        g0x = -(g1x + g2x + g3x)
        g0y = -(g1y + g2y + g3y)
        g0z = -(g1z + g2z + g3z)
        grad_sq = (g0x * g0x + g0y * g0y + g0z * g0z + g1x * g1x + g1y * g1y
                   + g1z * g1z + g2x * g2x + g2y * g2y + g2z * g2z + g3x * g3x
                   + g3y * g3y + g3z * g3z)
        length = 1.0 / np.sqrt(grad_sq)
        ratio = vol / S[R_VOL0 * BLOCK + lane]
        # Hughes-Winget rotation of the old stress: R = I + f (What + What^2),
        # What the skew matrix of t = dt/2 * axial(W), f = 2 / (1 + |t|^2)
        dxx = lxx
        dyy = lyy
        dzz = lzz
        dxy = 0.5 * (lxy + lyx)
        dyz = 0.5 * (lyz + lzy)
        dzx = 0.5 * (lzx + lxz)
        tx = 0.5 * hd * (lzy - lyz)
        ty = 0.5 * hd * (lxz - lzx)
        tz = 0.5 * hd * (lyx - lxy)
        sxx = S[(R_SIG + 0) * BLOCK + lane]
        syy = S[(R_SIG + 1) * BLOCK + lane]
        szz = S[(R_SIG + 2) * BLOCK + lane]
        sxy = S[(R_SIG + 3) * BLOCK + lane]
        syz = S[(R_SIG + 4) * BLOCK + lane]
        szx = S[(R_SIG + 5) * BLOCK + lane]
        tt = tx * tx + ty * ty + tz * tz
        f = 2.0 / (1.0 + tt)
        rxx = 1.0 + f * (tx * tx - tt)
        ryy = 1.0 + f * (ty * ty - tt)
        rzz = 1.0 + f * (tz * tz - tt)
        rxy = f * (-tz + tx * ty)
        ryx = f * (tz + tx * ty)
        rxz = f * (ty + tx * tz)
        rzx = f * (-ty + tx * tz)
        ryz = f * (-tx + ty * tz)
        rzy = f * (tx + ty * tz)
        txx = rxx * sxx + rxy * sxy + rxz * szx
        txy = rxx * sxy + rxy * syy + rxz * syz
        txz = rxx * szx + rxy * syz + rxz * szz
        tyx = ryx * sxx + ryy * sxy + ryz * szx
        tyy = ryx * sxy + ryy * syy + ryz * syz
        tyz = ryx * szx + ryy * syz + ryz * szz
        tzx = rzx * sxx + rzy * sxy + rzz * szx
        tzy = rzx * sxy + rzy * syy + rzz * syz
        tzz = rzx * szx + rzy * syz + rzz * szz
        oxx = txx * rxx + txy * rxy + txz * rxz
        oyy = tyx * ryx + tyy * ryy + tyz * ryz
        ozz = tzx * rzx + tzy * rzy + tzz * rzz
        oxy = txx * ryx + txy * ryy + txz * ryz
        oyz = tyx * rzx + tyy * rzy + tyz * rzz
        ozx = tzx * rxx + tzy * rxy + tzz * rxz
        # pressure (rate form, or nodal-averaged) and deviator trial + return map
        tr_d = dxx + dyy + dzz
        mean_rot = (oxx + oyy + ozz) / 3.0
        p_rate = -mean_rot - k_dt * tr_d
        pressure = p_rate + nodal_weight * (S[R_PN * BLOCK + lane] - p_rate)
        third_tr = tr_d / 3.0
        qxx = oxx - mean_rot + two_g_dt * (dxx - third_tr)
        qyy = oyy - mean_rot + two_g_dt * (dyy - third_tr)
        qzz = ozz - mean_rot + two_g_dt * (dzz - third_tr)
        qxy = oxy + two_g_dt * dxy
        qyz = oyz + two_g_dt * dyz
        qzx = ozx + two_g_dt * dzx
        j2x2 = (qxx * qxx + qyy * qyy + qzz * qzz
                + 2.0 * (qxy * qxy + qyz * qyz + qzx * qzx))
        q_trial = np.sqrt(1.5 * j2x2)
        ep_old = S[R_EP * BLOCK + lane]
        flow = yield_stress + hardening * ep_old
        dep = max(q_trial - flow, 0.0) / (3.0 * G + hardening)
        scale = 1.0 - 3.0 * G * dep / max(q_trial, 1e-300)
        nxx = scale * qxx - pressure
        nyy = scale * qyy - pressure
        nzz = scale * qzz - pressure
        nxy = scale * qxy
        nyz = scale * qyz
        nzx = scale * qzx
        S[(R_SIG + 0) * BLOCK + lane] = nxx
        S[(R_SIG + 1) * BLOCK + lane] = nyy
        S[(R_SIG + 2) * BLOCK + lane] = nzz
        S[(R_SIG + 3) * BLOCK + lane] = nxy
        S[(R_SIG + 4) * BLOCK + lane] = nyz
        S[(R_SIG + 5) * BLOCK + lane] = nzx
        S[R_EP * BLOCK + lane] = ep_old + dep
        # energies over the step n-1 -> n (mid-step stress power), masked
        mask = S[R_MASK * BLOCK + lane]
        power = ((oxx + nxx) * dxx + (oyy + nyy) * dyy + (ozz + nzz) * dzz
                 + 2.0 * ((oxy + nxy) * dxy + (oyz + nyz) * dyz + (ozx + nzx) * dzx))
        S[R_W * BLOCK + lane] = mask * 0.5 * power * vol_mid * dt_prev
        S[(R_W + 1) * BLOCK + lane] = mask * vol_mid * dep * (flow + 0.5 * hardening * dep)
        # bulk viscosity (compression only) and the stable step
        rho_cur = rho * S[R_RHO * BLOCK + lane] / ratio   # mass-scaled density
        c_wave = np.sqrt(M / rho_cur)
        compress = min(tr_d, 0.0)
        q_visc = rho_cur * length * (q2 * length * compress * compress
                                     - q1 * c_wave * compress)
        S[(R_W + 2) * BLOCK + lane] = -mask * q_visc * tr_d * vol_mid * dt_prev
        # the viscosity's share of the step, in compression only (as q itself)
        q_speed = (q1 * c_wave - q2 * length * compress) * (compress < 0.0)
        S[R_DT * BLOCK + lane] = length / (q_speed + np.sqrt(q_speed * q_speed
                                                             + c_wave * c_wave))
        S[R_RATIO * BLOCK + lane] = ratio
        # internal force at x^n: f_a = -V (sigma - q I) grad N_a; padded lanes add 0
        mvol = -vol * mask
        fxx = mvol * (nxx - q_visc)
        fyy = mvol * (nyy - q_visc)
        fzz = mvol * (nzz - q_visc)
        fxy = mvol * nxy
        fyz = mvol * nyz
        fzx = mvol * nzx
        S[(R_F + 0) * BLOCK + lane] = fxx * g0x + fxy * g0y + fzx * g0z
        S[(R_F + 1) * BLOCK + lane] = fxy * g0x + fyy * g0y + fyz * g0z
        S[(R_F + 2) * BLOCK + lane] = fzx * g0x + fyz * g0y + fzz * g0z
        S[(R_F + 3) * BLOCK + lane] = fxx * g1x + fxy * g1y + fzx * g1z
        S[(R_F + 4) * BLOCK + lane] = fxy * g1x + fyy * g1y + fyz * g1z
        S[(R_F + 5) * BLOCK + lane] = fzx * g1x + fyz * g1y + fzz * g1z
        S[(R_F + 6) * BLOCK + lane] = fxx * g2x + fxy * g2y + fzx * g2z
        S[(R_F + 7) * BLOCK + lane] = fxy * g2x + fyy * g2y + fyz * g2z
        S[(R_F + 8) * BLOCK + lane] = fzx * g2x + fyz * g2y + fzz * g2z
        S[(R_F + 9) * BLOCK + lane] = fxx * g3x + fxy * g3y + fzx * g3z
        S[(R_F + 10) * BLOCK + lane] = fxy * g3x + fyy * g3y + fyz * g3z
        S[(R_F + 11) * BLOCK + lane] = fzx * g3x + fyz * g3y + fzz * g3z
    return _lane_sum(S, R_W), _lane_sum(S, R_W + 1), _lane_sum(S, R_W + 2)


@njit(**ORDERED_OPTIONS)
def _lane_sum(S, row):
    """Sum of one row's lanes in a fixed order (four interleaved partial sums, then pairwise):
    the same bits whatever LLVM makes of the code around it."""
    a = 0.0
    b = 0.0
    c = 0.0
    d = 0.0
    for lane in range(0, BLOCK, 4):
        a += S[row * BLOCK + lane]
        b += S[row * BLOCK + lane + 1]
        c += S[row * BLOCK + lane + 2]
        d += S[row * BLOCK + lane + 3]
    return (a + b) + (c + d)


@njit(parallel=True, **KERNEL_OPTIONS)
def element_pass(x, v, tets, vol0, stress, eps_p, p_nodal, nodal_weight, dt_prev,
                 K, G, rho, yield_stress, hardening, q1, q2, force_buf, bounds, out,
                 density_scale):
    """One element pass of the explicit step at time n, with x = x^n and v = v^(n-1/2).

    For every tet: velocity gradient on the mid-step geometry x^(n-1/2) = x^n - dt/2 v (a rigid
    rotation then gives an exactly skew gradient, see material.py), stress update
    sigma^(n-1) -> sigma^n (material.py), bulk viscosity q, internal force
    -V (sigma - q I) grad N_a at x^n scattered into this chunk's buffer ``force_buf[c]``, and the
    stable time step l / (Q + sqrt(Q^2 + c^2)) (LS-DYNA's formula with bulk viscosity).
    ``density_scale`` (per tet, >= 1) multiplies rho in the wave speed and the viscosity: the
    selective mass scaling of :func:`mass_scale_factors` (ones = none).

    ``nodal_weight`` 0.0: element pressure (rate form, p' = -K tr D); 1.0: the mean of the 4
    nodal pressures ``p_nodal`` (nodal-averaged pressure tet); w in (0, 1): the stabilized
    nodal-pressure tet, w p_nodal_mean + (1 - w) K ln(V0/V) with the element's own current
    volume V (total form: a rate-form own pressure would start each step from the blended one
    and lose its history), which keeps single elements from collapsing. ``bounds`` splits the
    tets into chunks, one per thread and force buffer; ``out[c]`` receives the chunk's sums
    (OUT_*). The split is fixed, so results do not depend on scheduling: a rerun is
    bit-identical.

    Each chunk runs in blocks of BLOCK tets, in three loops: a scalar gather of the block's node
    and element data into the scratch rows S, the branch-free element math over the lanes
    (element_block, vectorised), and a scalar store of the state and scatter-add of the forces.
    Indices are converted to unsigned (``np.uintp``) and node data read through flat views
    (index 3 n + k) before indexing: numba wraps negative signed indices around and multiplies
    by runtime strides, several integer instructions per indexed access, and the gather and
    scatter are nothing but indexed accesses. The last
    block of a chunk is padded with copies of the chunk's last tet, masked out of the sums and
    forces (the copies store the same stress), so that every loop has the fixed trip count
    BLOCK and no branch. ``tets`` may be int32 (FemSolver passes it so: half the index traffic)
    or int64.
    """
    n_chunks = len(bounds) - 1
    hd = 0.5 * dt_prev
    use_nodal = nodal_weight != 0.0
    # the nodal pressure, stabilized by the element's own (see the docstring), is gathered into
    # R_PN; the element math then takes R_PN whole
    stabilized = use_nodal and nodal_weight != 1.0
    own_weight = 1.0 - nodal_weight
    block_weight = 1.0 if use_nodal else 0.0
    xf = x.reshape(x.size)
    vf = v.reshape(v.size)
    for c in prange(n_chunks):
        fbf = force_buf[c].reshape(force_buf.shape[1] * 3)   # flat views: index 3 n + k
        S = np.zeros(N_ROWS * BLOCK)
        node = np.zeros(4 * BLOCK, np.uintp)
        last = bounds[c + 1] - 1
        w_int = 0.0
        w_pl = 0.0
        w_visc = 0.0
        min_dt = np.inf
        min_ratio = np.inf
        for b0 in range(bounds[c], bounds[c + 1], BLOCK):
            # ---- gather (indirect loads)
            for lane in range(BLOCK):
                S[R_MASK * BLOCK + lane] = 1.0 if b0 + lane <= last else 0.0
                e = np.uintp(min(b0 + lane, last))
                n0 = np.uintp(tets[e, 0])
                n1 = np.uintp(tets[e, 1])
                n2 = np.uintp(tets[e, 2])
                n3 = np.uintp(tets[e, 3])
                node[lane] = n0
                node[BLOCK + lane] = n1
                node[2 * BLOCK + lane] = n2
                node[3 * BLOCK + lane] = n3
                i0 = n0 * THREE
                i1 = n1 * THREE
                i2 = n2 * THREE
                i3 = n3 * THREE
                S[(R_X + 0) * BLOCK + lane] = xf[i0]
                S[(R_X + 1) * BLOCK + lane] = xf[i0 + ONE]
                S[(R_X + 2) * BLOCK + lane] = xf[i0 + TWO]
                S[(R_X + 3) * BLOCK + lane] = xf[i1]
                S[(R_X + 4) * BLOCK + lane] = xf[i1 + ONE]
                S[(R_X + 5) * BLOCK + lane] = xf[i1 + TWO]
                S[(R_X + 6) * BLOCK + lane] = xf[i2]
                S[(R_X + 7) * BLOCK + lane] = xf[i2 + ONE]
                S[(R_X + 8) * BLOCK + lane] = xf[i2 + TWO]
                S[(R_X + 9) * BLOCK + lane] = xf[i3]
                S[(R_X + 10) * BLOCK + lane] = xf[i3 + ONE]
                S[(R_X + 11) * BLOCK + lane] = xf[i3 + TWO]
                S[(R_V + 0) * BLOCK + lane] = vf[i0]
                S[(R_V + 1) * BLOCK + lane] = vf[i0 + ONE]
                S[(R_V + 2) * BLOCK + lane] = vf[i0 + TWO]
                S[(R_V + 3) * BLOCK + lane] = vf[i1]
                S[(R_V + 4) * BLOCK + lane] = vf[i1 + ONE]
                S[(R_V + 5) * BLOCK + lane] = vf[i1 + TWO]
                S[(R_V + 6) * BLOCK + lane] = vf[i2]
                S[(R_V + 7) * BLOCK + lane] = vf[i2 + ONE]
                S[(R_V + 8) * BLOCK + lane] = vf[i2 + TWO]
                S[(R_V + 9) * BLOCK + lane] = vf[i3]
                S[(R_V + 10) * BLOCK + lane] = vf[i3 + ONE]
                S[(R_V + 11) * BLOCK + lane] = vf[i3 + TWO]
                for k in range(6):
                    S[(R_SIG + k) * BLOCK + lane] = stress[k, e]
                S[R_EP * BLOCK + lane] = eps_p[e]
                S[R_VOL0 * BLOCK + lane] = vol0[e]
                S[R_RHO * BLOCK + lane] = density_scale[e]
                if use_nodal:
                    pn = 0.25 * (p_nodal[n0] + p_nodal[n1] + p_nodal[n2] + p_nodal[n3])
                    if stabilized:
                        pn += own_weight * (K * np.log(vol0[e] / _tet_volume(xf, i0, i1, i2, i3))
                                            - pn)
                    S[R_PN * BLOCK + lane] = pn
                else:
                    S[R_PN * BLOCK + lane] = 0.0
            # ---- branch-free element math over the lanes (vectorised, see element_block)
            dw_int, dw_pl, dw_visc = element_block(S, hd, dt_prev, K, G, rho, yield_stress,
                                                   hardening, q1, q2, block_weight)
            w_int += dw_int
            w_pl += dw_pl
            w_visc += dw_visc
            # ---- store the state, reduce min dt / volume ratio, scatter-add the forces into
            # this chunk's buffer (no other thread writes it)
            for lane in range(BLOCK):
                e = np.uintp(min(b0 + lane, last))
                for k in range(6):
                    stress[k, e] = S[(R_SIG + k) * BLOCK + lane]
                eps_p[e] = S[R_EP * BLOCK + lane]
                min_dt = min(min_dt, S[R_DT * BLOCK + lane])
                min_ratio = min(min_ratio, S[R_RATIO * BLOCK + lane])
                for a in range(4):
                    na = node[a * BLOCK + lane] * THREE
                    fbf[na] += S[(R_F + 3 * a) * BLOCK + lane]
                    fbf[na + ONE] += S[(R_F + 3 * a + 1) * BLOCK + lane]
                    fbf[na + TWO] += S[(R_F + 3 * a + 2) * BLOCK + lane]
        out[c, OUT_INTERNAL_WORK] = w_int
        out[c, OUT_PLASTIC_WORK] = w_pl
        out[c, OUT_VISCOUS_WORK] = w_visc
        out[c, OUT_MIN_DT] = min_dt
        out[c, OUT_MIN_VOLUME_RATIO] = min_ratio


@njit(inline="always", **KERNEL_OPTIONS)
def _tet_volume(xf, i0, i1, i2, i3):
    """Volume of the tet with nodes at flat offsets i0..i3 of xf (positive orientation)."""
    ax = xf[i1] - xf[i0]
    ay = xf[i1 + ONE] - xf[i0 + ONE]
    az = xf[i1 + TWO] - xf[i0 + TWO]
    bx = xf[i2] - xf[i0]
    by = xf[i2 + ONE] - xf[i0 + ONE]
    bz = xf[i2 + TWO] - xf[i0 + TWO]
    cx = xf[i3] - xf[i0]
    cy = xf[i3 + ONE] - xf[i0 + ONE]
    cz = xf[i3 + TWO] - xf[i0 + TWO]
    return (ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)) / 6.0


@njit(parallel=True, **KERNEL_OPTIONS)
def volume_pass(x, tets, vol_buf, bounds):
    """Scatter a quarter of each current tet volume to its nodes (nodal-averaged pressure).
    Unsigned indices and a flat view of x, as in element_pass."""
    xf = x.reshape(x.size)
    for c in prange(len(bounds) - 1):
        vb = vol_buf[c]
        for e in range(np.uintp(bounds[c]), np.uintp(bounds[c + 1])):
            n0 = np.uintp(tets[e, 0])
            n1 = np.uintp(tets[e, 1])
            n2 = np.uintp(tets[e, 2])
            n3 = np.uintp(tets[e, 3])
            i0 = n0 * THREE
            i1 = n1 * THREE
            i2 = n2 * THREE
            i3 = n3 * THREE
            # a quarter by an exact power-of-two scaling: the same bits as the triple product / 24
            quarter = 0.25 * _tet_volume(xf, i0, i1, i2, i3)
            vb[n0] += quarter
            vb[n1] += quarter
            vb[n2] += quarter
            vb[n3] += quarter


@njit(parallel=True, **KERNEL_OPTIONS)
def nodal_pressure(vol_buf, nodal_vol0, K, p_nodal):
    """p_node = K ln(V0_node / V_node) from the per-chunk volume buffers, which it zeroes."""
    n_chunks = vol_buf.shape[0]
    for i in prange(len(nodal_vol0)):
        total = 0.0
        for c in range(n_chunks):
            total += vol_buf[c, i]
            vol_buf[c, i] = 0.0
        p_nodal[i] = K * np.log(nodal_vol0[i] / total)
