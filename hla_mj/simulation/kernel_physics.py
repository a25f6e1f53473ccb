"""The force models of the compiled kernel (:mod:`hla_mj.simulation.kernel`), as
numba functions inlined into it: the wind at each point, hull, tail panel, rotor and
propeller, payload, the Kirchhoff terms; each the same as its numpy reference in
:mod:`hla_mj.forces` (tested to 1e-12)."""
from __future__ import annotations

import math

from numba import carray, njit

from hla_mj.simulation.kernel_layout import (
    _TWO_PI,
    B_DIST,
    B_H_A1,
    B_H_A2,
    B_H_AREA_S,
    B_H_B,
    B_H_CD0,
    B_H_ETACDC,
    B_H_FCF,
    B_H_JD0,
    B_H_JD1,
    B_H_MUNK,
    B_H_N,
    B_H_VOL,
    B_H_X,
    B_H_X_S,
    B_NDIST,
    B_P_CD0A,
    B_P_CT,
    B_P_INV_OM,
    B_P_INV_VT,
    B_P_KA,
    B_P_KAPPA,
    B_P_KB,
    B_P_KBH,
    B_P_N,
    B_P_P0,
    B_P_SA4,
    B_P_TW,
    B_P_VT,
    B_R_CT,
    B_R_IGRAD,
    B_R_INV_OM,
    B_R_INV_VT,
    B_R_KA,
    B_R_KAPPA,
    B_R_KB,
    B_R_KBH,
    B_R_KD,
    B_R_KH,
    B_R_LOCK,
    B_R_NU2,
    B_R_NU2M1,
    B_R_P0,
    B_R_P0K,
    B_R_PHASE_IM,
    B_R_PHASE_RE,
    B_R_SA4,
    B_R_TW,
    B_R_VT,
    B_STEADY,
    B_T_A,
    B_T_A1P,
    B_T_A2P,
    B_T_AREA,
    B_T_CD0,
    B_T_CHORD,
    B_T_CN90,
    B_T_KI,
    B_T_NORMAL,
    B_Y_CDA,
    B_Y_DIAG,
    B_Y_H,
    B_Y_K,
    B_Y_KX,
    B_Y_S0,
    B_Y_TK,
    B_Y_W,
    B_Y_X,
    D_ANGLE,
    D_AXIS,
    D_BASE,
    D_D,
    D_DIR,
    D_DUR,
    D_DX,
    D_FWD,
    D_GRID,
    D_GROUPS,
    D_L,
    D_LAT,
    D_NOUT,
    D_ORIGIN,
    D_PEAK,
    D_ROWS,
    D_SIZE,
    D_SPATIAL,
    D_START,
    D_T0,
    D_TYPE,
    D_V,
    D_WIND,
    D_X0,
    U_GRID_TOP,
    U_PROP_S,
    U_ROT_S,
    U_STATUS,
)
from hla_mj.simulation.kernel_native import MAX_VEHICLES, _as_f64p, _as_i64p, _table_address

__all__ = ["ramp_t", "smooth_down", "dist_field", "tau_eta", "record", "wind_at", "hull", "tail_panel", "inflow", "rotor", "propeller", "kirchhoff", "payload"]

# ---------------------------------------------------------------------------- the kernel
_jit = njit(cache=True, inline="always", error_model="numpy")


@_jit
def ramp_t(angle, a1, a2):
    """The clamped ramp ``t`` in [0, 1] from ``a1`` to ``a2``, formed as ``numpy.interp``
    forms it (slope times offset)."""
    if angle < a1:
        return 0.0
    if angle >= a2:
        return 1.0
    return (1.0 / (a2 - a1)) * (angle - a1)


@_jit
def smooth_down(angle, a1, a2):
    """1 below ``a1``, 0 above ``a2``, the C1 cubic ``1 - t^2 (3 - 2 t)`` between."""
    t = ramp_t(angle, a1, a2)
    return 1.0 - t * t * (3.0 - 2.0 * t)


@_jit
def dist_field(B, o, tau, eta, out, j):
    """Disturbance at block offset ``o``: its field at gust time ``tau`` (s) and lateral
    air-mass position ``eta`` (m) into ``out[3 j: 3 j + 3]`` (NED, m/s).

    Returns (status, grid row asked for): status 0 ok, 1 past the generated
    turbulence field, 2 before its start.
    """
    if int(B[o + D_TYPE]) == 1:
        # one-minus-cosine (hla_mj.atmosphere.gusts.one_minus_cosine)
        s = (tau - B[o + D_START]) / B[o + D_DUR]
        mag = 0.5 * B[o + D_PEAK] * (1.0 - math.cos(_TWO_PI * s)) if 0.0 <= s <= 1.0 else 0.0
        out[3 * j] = mag * B[o + D_DIR]
        out[3 * j + 1] = mag * B[o + D_DIR + 1]
        out[3 * j + 2] = mag * B[o + D_DIR + 2]
        return 0, 0
    if int(B[o + D_TYPE]) == 3:
        # wind shift (hla_mj.atmosphere.wind_shift.WindShift: turned, then __call__), term
        # by term: the steady wind base turned by angle * x about the vertical, less base
        x = min(max((tau - B[o + D_START]) / B[o + D_DUR], 0.0), 1.0)
        a = B[o + D_ANGLE] * x
        c, s = math.cos(a), math.sin(a)
        b0, b1 = B[o + D_BASE], B[o + D_BASE + 1]
        out[3 * j] = c * b0 - s * b1 - b0
        out[3 * j + 1] = s * b0 + c * b1 - b1
        out[3 * j + 2] = 0.0
        return 0, 0
    # Dryden (DrydenTurbulence._field): linear interpolation on the generated grid
    xi = B[o + D_V] * (tau - B[o + D_T0])
    s = (xi - B[o + D_X0]) / B[o + D_DX]
    nout = int(B[o + D_NOUT])
    rows = int(B[o + D_ROWS])
    g = carray(_as_f64p(int(B[o + D_GRID])), rows * nout)
    status = 0
    if s < 0.0:
        status = 2
        s = 0.0
    i = int(math.floor(s))
    top = i + 2
    if top > rows:
        status = 1
        i = rows - 2
    f = s - i
    r0 = i * nout
    r1 = r0 + nout
    gu = g[r0] * (1.0 - f) + g[r1] * f
    gv = g[r0 + 1] * (1.0 - f) + g[r1 + 1] * f
    gw = g[r0 + 2] * (1.0 - f) + g[r1 + 2] * f
    if nout == 4:
        gw = gw + eta * (g[r0 + 3] * (1.0 - f) + g[r1 + 3] * f)
    for k in range(3):
        out[3 * j + k] = gu * B[o + D_FWD + k] + gv * B[o + D_LAT + k]
    out[3 * j + 2] += gw
    return status, top


@_jit
def tau_eta(B, o, t, px, py, pz):
    """Gust time and lateral position of a point (NED) in a frozen field (penetration)."""
    dt = t - B[o + D_T0]
    rx = px - B[o + D_ORIGIN] - B[o + D_WIND] * dt
    ry = py - B[o + D_ORIGIN + 1] - B[o + D_WIND + 1] * dt
    rz = pz - B[o + D_ORIGIN + 2] - B[o + D_WIND + 2] * dt
    tau = B[o + D_T0] + (rx * B[o + D_AXIS] + ry * B[o + D_AXIS + 1]
                         + rz * B[o + D_AXIS + 2]) / B[o + D_V]
    eta = rx * B[o + D_LAT] + ry * B[o + D_LAT + 1] + rz * B[o + D_LAT + 2]
    return tau, eta


@_jit
def record(U, k, st, top):
    if st != 0 and U[U_STATUS] == 0.0:
        U[U_STATUS] = st
    if top > U[U_GRID_TOP + k]:
        U[U_GRID_TOP + k] = top


@_jit
def wind_at(B, U, t, pts, groups, g0, npts, cx, cy, cz, Rn, out, tmp):
    """The wind field (hla_mj.wind.WindField) at points, NED.

    ``pts[3 j: 3 j + 3]`` (NED, m) of group ``groups[g0 + j]``, j < npts ->
    ``out[3 j: 3 j + 3]`` (NED, m/s). ``(cx, cy, cz)`` and ``Rn`` (row-major
    3x3) are the hull c.v. and the matrix of :func:`hla_mj.atmosphere.gusts._hull_pose`
    for the four-point model; ``tmp`` (15) is scratch.
    """
    for j in range(npts):
        out[3 * j] = B[B_STEADY]
        out[3 * j + 1] = B[B_STEADY + 1]
        out[3 * j + 2] = B[B_STEADY + 2]
    for k in range(int(B[B_NDIST])):
        o = B_DIST + k * D_SIZE
        if B[o + D_TYPE] == 0.0:
            continue
        hit = False
        for j in range(npts):
            if B[o + D_GROUPS + groups[g0 + j]] != 0.0:
                hit = True
        if not hit:
            continue
        sp = int(B[o + D_SPATIAL])
        if sp == 2:
            # four-point: nose, tail, right, left, each at its own penetration time
            L = B[o + D_L]
            D = B[o + D_D]
            for qq in range(4):
                bx = 0.5 * L if qq == 0 else (-0.5 * L if qq == 1 else 0.0)
                by = 0.5 * D if qq == 2 else (-0.5 * D if qq == 3 else 0.0)
                ex = cx + (bx * Rn[0] + by * Rn[1])          # c + ref_b @ Rn.T
                ey = cy + (bx * Rn[3] + by * Rn[4])
                ez = cz + (bx * Rn[6] + by * Rn[7])
                tau, eta = tau_eta(B, o, t, ex, ey, ez)
                st, top = dist_field(B, o, tau, eta, tmp, qq)
                record(U, k, st, top)
        for j in range(npts):
            if B[o + D_GROUPS + groups[g0 + j]] == 0.0:
                continue
            if sp == 0:
                st, top = dist_field(B, o, t, 0.0, tmp, 4)
                record(U, k, st, top)
            elif sp == 1:
                tau, eta = tau_eta(B, o, t, pts[3 * j], pts[3 * j + 1], pts[3 * j + 2])
                st, top = dist_field(B, o, tau, eta, tmp, 4)
                record(U, k, st, top)
            else:
                # mean + G_x x + G_y y at the body-axis position (pts - c) @ Rn
                dx = pts[3 * j] - cx
                dy = pts[3 * j + 1] - cy
                dz = pts[3 * j + 2] - cz
                xb = dx * Rn[0] + dy * Rn[3] + dz * Rn[6]
                yb = dx * Rn[1] + dy * Rn[4] + dz * Rn[7]
                L = B[o + D_L]
                D = B[o + D_D]
                for c in range(3):
                    mean = (tmp[c] + tmp[3 + c] + tmp[6 + c] + tmp[9 + c]) / 4.0
                    gx = (tmp[c] - tmp[3 + c]) / L
                    gy = (tmp[6 + c] - tmp[9 + c]) / D
                    tmp[12 + c] = mean + xb * gx + yb * gy
            out[3 * j] += tmp[12]
            out[3 * j + 1] += tmp[13]
            out[3 * j + 2] += tmp[14]


@_jit
def hull(B, u, v, w, p, q, r, rho, F, M):
    """Viscous hull loads (hla_mj.forces.hull), paper axes, about the c.v."""
    n = int(B[B_H_N])
    eta_half = 0.5 * B[B_H_ETACDC]
    fy = fz = my = mz = 0.0
    for i in range(n):
        x = B[B_H_X + i]
        b = B[B_H_B + i]
        cy = v + r * x
        cz = w - q * x
        h = _hyp(cy, cz)
        fy += -eta_half * b * cy * h
        fz += -eta_half * b * cz * h
        my += eta_half * b * x * cy * h
        mz += eta_half * b * x * cz * h
    au = abs(u)
    k = B[B_H_MUNK]
    # Jones & DeLaurier truncated potential flow, with the Munk removal
    jfy = -k * B[B_H_AREA_S] * (au * v + u * B[B_H_X_S] * r)
    jfz = -k * B[B_H_AREA_S] * (au * w - u * B[B_H_X_S] * q)
    c_jd = k * (B[B_H_JD0] - B[B_H_FCF] * B[B_H_VOL])
    jgy = c_jd * u * v + k * B[B_H_JD1] * au * r
    jgz = c_jd * u * w - k * B[B_H_JD1] * au * q
    c_mr = k * (B[B_H_FCF] - 1.0) * B[B_H_VOL]
    g = smooth_down(math.atan2(_hyp(v, w), au), B[B_H_A1], B[B_H_A2])
    hy = jgy * g + c_mr * u * v + my
    hz = jgz * g + c_mr * u * w + mz
    F[0] = -0.5 * B[B_H_CD0] * B[B_H_VOL] ** (2.0 / 3.0) * (u * au) * rho
    F[1] = (jfy * g + fy) * rho
    F[2] = (jfz * g + fz) * rho
    M[0] = 0.0
    M[1] = hz * rho
    M[2] = -hy * rho

@_jit
def tail_panel(B, i, vx, vy, vz, rho, F, M):
    nx, ny, nz = B[B_T_NORMAL + 3 * i], B[B_T_NORMAL + 3 * i + 1], B[B_T_NORMAL + 3 * i + 2]
    u = vx
    wn = vx * nx + vy * ny + vz * nz
    au = abs(u)
    aw = abs(wn)
    v2sq = u * u + wn * wn + 1e-24
    V2 = math.sqrt(v2sq)
    t = ramp_t(math.atan2(aw, au), B[B_T_A1P], B[B_T_A2P])
    sep = t * t * (3.0 - 2.0 * t)              # 1 - W, formed without cancellation
    W = 1.0 - sep
    cl = (B[B_T_A] * u) * wn / v2sq
    fcx = -B[B_T_CD0] * au * u
    fcz = -B[B_T_CN90] * aw * wn
    cd = B[B_T_CD0] + B[B_T_KI] * cl * cl
    fax = V2 * cl * wn - V2 * cd * u
    faz = -V2 * cl * u - V2 * cd * wn
    qs = 0.5 * B[B_T_AREA] * rho
    f0 = (fcx + W * (fax - fcx)) * qs
    f1 = (fcz + W * (faz - fcz)) * qs
    F[0] = f0 + f1 * nx
    F[1] = f1 * ny
    F[2] = f1 * nz
    dx = B[B_T_CHORD] * (0.25 * sep + 0.5 * W * (1.0 if u < 0.0 else 0.0))
    M[0] = 0.0
    M[1] = dx * f1 * nz
    M[2] = -dx * f1 * ny

@_jit
def _hyp(a, b):
    """sqrt(a^2 + b^2) (numpy's hypot in the reference: equal to an ulp, several times faster)."""
    return math.sqrt(a * a + b * b)


@_jit
def inflow(C, wz, mu2, kB, kBh, kappa):
    """Glauert momentum inflow by the fixed Newton steps of hla_mj.forces.rotor."""
    w_ = max(wz * C, 1e-30)
    aC = abs(C)
    sm = math.sqrt(mu2 + (w_ * w_) * 0.6 / (aC * (aC + wz * wz) + 1e-30))
    bp = wz * math.copysign(0.5, C) + kBh
    u = C / (_hyp(sm, math.sqrt(bp * bp + aC) - bp) + kB)
    for _ in range(3):
        lam = u - wz
        s = _hyp(sm, lam)
        rr = u * lam / s
        u = (u * rr + C) / (s + rr + kB)
    return u * kappa


@_jit
def _add_unit_loads(Fp, Mp, U, j, uf, um, f3, m3):
    """A rotor's or propeller's force and moment: onto its point's (at ``j``) and into its
    outputs (at ``uf``, ``um``)."""
    for k in range(3):
        Fp[j + k] += f3[k]
        Mp[j + k] += m3[k]
        U[uf + k] = f3[k]
        U[um + k] = m3[k]


@_jit
def _write_unit(U, s, T, P, Q, p_i, p_0, p_p, lam, qi):
    """The outputs a rotor and a propeller share, unit ``i`` at ``U[s + 4 k]``
    (the field order of :data:`ROTOR_FIELDS` / :data:`PROP_FIELDS`)."""
    U[s] = T
    U[s + 4] = P
    U[s + 8] = Q
    U[s + 12] = p_i
    U[s + 16] = p_0
    U[s + 20] = p_p
    U[s + 24] = lam
    U[s + 28] = qi


@_jit
def rotor(B, U, i, vx, vy, vz, p, q, th, lat, lon, d, rho, F, M):
    """One rotor (hla_mj.forces.rotor.rotor_forces), writes its outputs to U.

    The in-plane quantities are complex numbers in the reference; here their real and
    imaginary parts, multiplied as numpy multiplies them."""
    ivt = B[B_R_INV_VT]
    nx, ny, nz = vx * ivt, vy * ivt, vz * ivt
    mr = nx                                   # m = mu_x + i mu_y (counter-clockwise frame)
    wz = nz
    mi = ny * d
    mu2 = mr * mr + mi * mi
    Wr = p * B[B_R_INV_OM] * d                 # W = (p + i q) / Omega
    Wi = q * B[B_R_INV_OM]
    ar, ai = lon, lat * d                     # C = (lon + i lat) * neg_phase
    br, bi = B[B_R_PHASE_RE], B[B_R_PHASE_IM]
    Cr = ar * br - ai * bi
    Ci = ar * bi + ai * br
    # A2 = th (mu2 + 2/3) - mu2 tw/4 + Re(conj(m) (C + W/2))
    xr = Cr + Wr * 0.5
    xi = Ci + Wi * 0.5
    A2 = (th * (mu2 + 2.0 / 3.0) - mu2 * (B[B_R_TW] / 4.0)) + (mr * xr - (-mi) * xi)
    Cth = (A2 + wz) * B[B_R_KA]
    qi = inflow(Cth, wz, mu2, B[B_R_KB], B[B_R_KBH], B[B_R_KAPPA])
    lam = qi - wz
    ct2 = A2 - lam
    T = ct2 * (0.5 * B[B_R_CT] * rho)
    gam = B[B_R_LOCK] * rho
    eps = 8.0 * B[B_R_NU2M1] / gam
    tw = B[B_R_TW]
    b0 = (((ct2 * 12.0 + th) + mu2 * (tw * 72.0 / 32.0 - th * 3.0) + tw * 72.0 / 160.0)
          * (gam / (72.0 * B[B_R_NU2])))
    acr = lam * 2.0 - th * (8.0 / 3.0)
    aci = b0 * (4.0 / 3.0)
    # mh = m m / 2
    mmr = mr * mr - mi * mi
    mmi = mr * mi + mi * mr
    mhr = mmr * 0.5 - mmi * 0.0
    mhi = mmr * 0.0 + mmi * 0.5
    # G = m ac - C (mu2 + 1) - mh conj(C) - W (1 + 16 i / gam)
    g1r = mr * acr - mi * aci
    g1i = mr * aci + mi * acr
    k1 = mu2 + 1.0
    g2r = Cr * k1 - Ci * 0.0
    g2i = Cr * 0.0 + Ci * k1
    g3r = mhr * Cr - mhi * (-Ci)
    g3i = mhr * (-Ci) + mhi * Cr
    gy = 16.0 / gam
    g4r = Wr * 1.0 - Wi * gy
    g4i = Wr * gy + Wi * 1.0
    Gr = ((g1r - g2r) - g3r) - g4r
    Gi = ((g1i - g2i) - g3i) - g4i
    # inflow gradient: G += m (q i f / (|(mu, lambda)| + |lambda| + tiny))
    den = math.sqrt(mu2 + lam * lam) + abs(lam) + 1e-30
    hr = (qi * 0.0 - 0.0 * B[B_R_IGRAD]) / den
    hi = (qi * B[B_R_IGRAD] + 0.0 * 0.0) / den
    Gr += mr * hr - mi * hi
    Gi += mr * hi + mi * hr
    # tau = (G (1 + i eps) + mh conj(G)) / ((1 + eps^2) - mu2^2 / 4)
    t1r = Gr * 1.0 - Gi * eps
    t1i = Gr * eps + Gi * 1.0
    t2r = mhr * Gr - mhi * (-Gi)
    t2i = mhr * (-Gi) + mhi * Gr
    dd = (1.0 + eps * eps) - mu2 * mu2 * 0.25
    tx = (t1r + t2r) / dd
    tyc = (t1i + t2i) / dd
    ty = tyc * d
    sc = T / _hyp(1.0, _hyp(tx, tyc))
    kd = B[B_R_KD] * rho
    F[0] = tx * sc - nx * kd
    F[1] = ty * sc - ny * kd
    F[2] = -1.0 * sc - nz * 0.0
    vt = B[B_R_VT]
    p_i = T * qi * vt
    p_0 = (mu2 * B[B_R_P0K] + 1.0) * (B[B_R_P0] * rho)
    p_p = F[0] * vx + F[1] * vy + F[2] * vz
    P = p_i + p_0 + p_p
    Q = P * B[B_R_INV_OM]
    kh = B[B_R_KH]
    M[0] = ty * kh
    M[1] = tx * -kh
    M[2] = Q * d
    s = U_ROT_S + i
    _write_unit(U, s, T, P, Q, p_i, p_0, p_p, lam, qi)
    U[s + 32] = math.sqrt(mu2)
    U[s + 36] = b0
    U[s + 40] = -tx
    U[s + 44] = ty
    U[s + 48] = ct2 * B[B_R_SA4]


@_jit
def propeller(B, U, i, vx, vy, vz, th, d, rho, F, M):
    """One propeller (hla_mj.forces.propeller.propeller_forces), outputs to U."""
    ivt = B[B_P_INV_VT]
    nx, ny, nz = vx * ivt, vy * ivt, vz * ivt
    wz = -nx
    mu2 = ny * ny + nz * nz
    A2 = th * (mu2 + 2.0 / 3.0) - mu2 * (B[B_P_TW] / 4.0)
    C = (A2 + wz) * B[B_P_KA]
    qi = inflow(C, wz, mu2, B[B_P_KB], B[B_P_KBH], B[B_P_KAPPA])
    lam = qi - wz
    ct2 = A2 - lam
    T = ct2 * (B[B_P_CT] * rho)
    cn = (lam * (th - B[B_P_TW] / 4.0) + B[B_P_CD0A]) * (B[B_P_N] * rho)
    F[0] = T
    F[1] = -ny * cn
    F[2] = -nz * cn
    p_i = T * qi * B[B_P_VT]
    p_0 = (mu2 * 3.0 + 1.0) * (B[B_P_P0] * rho)
    p_p = F[0] * vx + F[1] * vy + F[2] * vz
    P = p_i + p_0 + p_p
    Q = P * B[B_P_INV_OM]
    M[0] = -Q * d
    M[1] = 0.0
    M[2] = 0.0
    s = U_PROP_S + i
    _write_unit(U, s, T, P, Q, p_i, p_0, p_p, lam, qi)
    U[s + 32] = wz * (-math.pi)
    U[s + 36] = ct2 * B[B_P_SA4]

@_jit
def kirchhoff(m1, m2, m3, j1, j2, j3, u, v, w, p, q, r, F, M):
    """-omega x (M11 v), -omega x (M22 omega) - v x (M11 v)."""
    a, b, c = m1 * u, m2 * v, m3 * w
    F[0] = -(q * c - r * b)
    F[1] = -(r * a - p * c)
    F[2] = -(p * b - q * a)
    ja, jb, jc = j1 * p, j2 * q, j3 * r
    M[0] = -(q * jc - r * jb) - (v * c - w * b)
    M[1] = -(r * ja - p * jc) - (w * a - u * c)
    M[2] = -(p * jb - q * ja) - (u * b - v * a)

@_jit
def payload(B, u, v, w, p, q, r, rho, F, M):
    """Container loads (hla_mj.forces.payload.payload_forces), payload axes."""
    fy = fz = mzy0 = mzy1 = 0.0
    for i in range(6):
        x = B[B_Y_X + i]
        cy = v + r * x
        cz = w - q * x
        ay = abs(cy) * cy
        az = abs(cz) * cz
        fy += ay * B[B_Y_K + i]
        fz += az * B[B_Y_K + 6 + i]
        mzy0 += ay * B[B_Y_KX + i]
        mzy1 += az * B[B_Y_KX + 6 + i]
    fy *= rho
    fz *= rho
    mzy0 *= rho
    mzy1 *= rho
    V = math.sqrt(u * u + (v * v + w * w))
    Vm = max(V, 1e-9)
    s0sq = B[B_Y_S0] * B[B_Y_S0]
    sy = v / Vm
    sz = w / Vm
    gy = max(1.0 - (sy * sy) / s0sq, 0.0)
    gz = max(1.0 - (sz * sz) / s0sq, 0.0)
    fy += (rho * B[B_Y_TK]) * V * v * (gy * gy)
    fz += (rho * B[B_Y_TK]) * V * w * (gz * gz)
    D = B_Y_DIAG
    kirchhoff(rho * B[D], rho * B[D + 1], rho * B[D + 2], rho * B[D + 3], rho * B[D + 4],
              rho * B[D + 5], u, v, w, p, q, r, F, M)
    F[0] -= (0.5 * rho * B[B_Y_CDA] * B[B_Y_W] * B[B_Y_H]) * abs(u) * u
    F[1] += fy
    F[2] += fz
    M[1] -= mzy1
    M[2] += mzy0

@_jit
def _ptr_at(dp, off):
    """The pointer stored at byte offset ``off`` of the struct at ``dp``."""
    return carray(_as_i64p(dp + off), 1)[0]


@_jit
def _lookup(ma):
    tab = carray(_as_i64p(_table_address()), 1 + 2 * MAX_VEHICLES)
    for e in range(tab[0]):
        if tab[1 + 2 * e] == ma:
            return tab[2 + 2 * e]
    return 0


# scratch layout (doubles, on MuJoCo's stack)
_S_QF, _S_V, _S_F, _S_M, _S_PW, _S_WIND, _S_TMP = 0, 16, 52, 88, 124, 160, 196
_S_F3, _S_M3, _S_RN, _S_R, _S_A, _S_SIZE = 211, 214, 217, 226, 235, 244

