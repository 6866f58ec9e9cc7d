"""The SPH pair sums of docs/model.md section 2, in gather form.

One parallel pass over particles ``i`` visits each neighbour ``j`` and accumulates, for
``i`` only (no write races): the momentum rate, the energy rate, the velocity gradient
(from which the continuity rate, the strain rate and the spin follow), the neighbour
count and the largest viscous ``|mu_ij|`` (for the time step). Every pair term is
antisymmetric (momentum) or symmetric (the rest) in i and j, so the sums conserve mass,
momentum and energy to round-off.

Every pair term is multiplied by the pair weight ``w_ij`` of ``coupling.py`` (through
``m_j w_ij``); with ``stress_only`` a weight outside [0, 1] multiplies only the stress
force and its work, and the other terms take it held in [0, 1] (docs/model.md section
5). Vectors and tensors are held in scalars padded to three dimensions
(``components.py``), so the loop allocates nothing and serves 1, 2 and 3 dimensions.
Physics a scene does not use arrives as ``None`` and is compiled out (docs/choices.md,
"Neighbour search and memory locality").
"""

import numpy as np
from numba import njit, prange

from .coupling import CROSS, CUT, PARTIAL, TENSION, clipped, in_tension, pair_weight
from .kernels import SUPPORT, kernel_dwq, kernel_w, kernel_wq
from .components import symmetric, vector
from .neighbours import row_range, rows_around, search_radius


@njit(cache=True, parallel=True)
def pair_rates(x, v, m, rho, h, p, c, sig, R, L, group, damage, continuity, kernel,
               alpha, beta, eps, lo, size, nc, start, order, hnear, coupling, astress,
               dv, drho, de, grad, hoop_sums, nn, mumax, stats):
    """Fill the rates of all particles. The inputs are in cell order (particles
    ``start[c]`` to ``start[c + 1] - 1`` lie in cell c; ``ordering.py`` puts them so); the
    rates of the a-th are written to row ``order[a]``, its row in the particles' own order
    (a permutation: each iteration writes rows no other does).

    ``c`` is the bulk sound speed (for the viscosity). ``sig`` is ``sigma / rho^2`` per
    particle (N, dim, dim), or ``None`` for a fluid (the stress is ``-P I``). ``grad``
    (N, dim, dim or ``None``) receives ``G_i^ab = sum_j (m_j/rho_j) (v_j - v_i)^a
    dW_ij/dx_i^b``. ``drho`` is written only when ``continuity``. ``hoop_sums`` (N, 2, or
    ``None``) is for axisymmetric runs (``axisymmetry.py``), where ``rho`` is the area
    density eta: it receives ``sum_j m_j (1 - rho_i/rho_j) dW_ij/dx_i``, eta_i times the
    SPH (d eta/dx)/eta in difference form (no free-surface term), and
    ``sum_j m_j q_ij/(2 rho_i) dW_ij/dx_i``, the radial force of i's share of the
    viscosity, whose viscous pressure there takes the mean of ``1/rho``
    (``q_ij (1/rho_i + 1/rho_j) / 2``) so that each share is one particle's. The
    kinematics (``grad``, ``drho``) are the plane's, with the areas ``m_j / rho_j``, and
    the stress terms their work partners: ``sig_i rho_i / rho_j + sig_j rho_j / rho_i``
    (``sigma_i / (rho_i eta_j) + sigma_j / (rho_j eta_i)``) in the force and
    ``sig_i rho_i / rho_j`` in i's work, so that the forces are those the stored energy
    implies (with ``sig_i + sig_j`` the strain rate whose work the energy equation counted
    would weigh ``v_j - v_i`` with ``m_j / eta_i``, which next to the axis is not the
    density's: docs/choices.md, "Axisymmetric runs").
    ``stats[i, b]`` (read only with ``group``) counts i's neighbours in group b: all, in
    tension, cut (w = 0), partial (w != 0, 1). ``R`` is the artificial stress of
    ``artificial_stress.py`` and ``astress = (n, 1 / w_dp)`` its exponent and the
    inverse of ``W(1/h_inp, 1)``, the kernel at one spacing for unit h. ``L`` (cell
    order, or ``None``) is the gradient correction of ``correction.py``: every pair term
    then uses ``(L_i + L_j)/2 grad W_ij``.
    """
    n = x.shape[0]
    dim = len(nc)  # a compile-time constant: the branches on it fold away
    two_d = dim > 1
    three_d = dim > 2
    weights, objects, criterion = coupling.weights, coupling.objects, coupling.criterion
    stress_only = coupling.stress_only
    an, iw_dp = astress
    for i in prange(n):
        o = order[i]
        ui = np.uint64(i)
        gi = -1
        if group is not None:
            gi = group[i]
            stats[o, :, :] = 0
        xi, yi, zi = vector(x, i, dim)
        vxi, vyi, vzi = vector(v, i, dim)
        hi = h[i]
        rhoi = rho[i]
        ci = c[i]
        if sig is not None:
            sxxi, sxyi, sxzi, syyi, syzi, szzi = symmetric(sig, i, dim)
        else:
            sxxi = -p[i] / (rhoi * rhoi)
            sxyi = sxzi = syzi = 0.0
            syyi = szzi = sxxi
        if R is not None:
            rxxi, rxyi, rxzi, ryyi, ryzi, rzzi = symmetric(R, i, dim)
        if L is not None:
            lxxi, lxyi, lxzi, lyyi, lyzi, lzzi = symmetric(L, i, dim)
        ax = ay = az = 0.0
        txx = txy = txz = tyx = tyy = tyz = tzx = tzy = tzz = 0.0
        gxx = gxy = gxz = gyx = gyy = gyz = gzx = gzy = gzz = 0.0
        qvisc = 0.0
        qrep = 0.0
        er = eq = 0.0
        count = 0
        mmax = 0.0
        reach = search_radius(xi, yi, zi, hi, lo, size, nc, hnear)
        block = rows_around(yi, zi, reach, lo, size, nc)
        for row in range(block[2]):
            first, end = row_range(row, block, xi, yi, zi, reach, lo, size, nc, start)
            # j unsigned: numba then drops the negative-index wraparound from each load
            for j in range(np.uint64(first), np.uint64(end)):
                if j == ui:
                    continue
                # z terms only under ``three_d``: 0 * a is not 0 for every a, so padding
                # with zeros would leave their arithmetic in the 1D and 2D code
                xj, yj, zj = vector(x, j, dim)
                dx = xi - xj
                dy = yi - yj
                r2 = dx * dx + dy * dy
                dz = 0.0
                if three_d:
                    dz = zi - zj
                    r2 += dz * dz
                hij = 0.5 * (hi + h[j])
                rs = SUPPORT * hij
                if r2 >= rs * rs:
                    continue
                count += 1
                if r2 == 0.0:
                    continue  # coincident pair: the gradient vanishes by symmetry
                r = np.sqrt(r2)
                ih = 1.0 / hij
                q = r * ih
                fac = kernel_dwq(kernel, q, ih, dim) / r
                gx = fac * dx
                gy = fac * dy
                gz = fac * dz if three_d else 0.0
                if L is not None:  # symmetric in i and j: G_ij stays antisymmetric
                    lxxj, lxyj, lxzj, lyyj, lyzj, lzzj = symmetric(L, j, dim)
                    lxx = 0.5 * (lxxi + lxxj)
                    if three_d:
                        lxy = 0.5 * (lxyi + lxyj)
                        lxz = 0.5 * (lxzi + lxzj)
                        lyy = 0.5 * (lyyi + lyyj)
                        lyz = 0.5 * (lyzi + lyzj)
                        lzz = 0.5 * (lzzi + lzzj)
                        gx, gy, gz = (lxx * gx + lxy * gy + lxz * gz,
                                      lxy * gx + lyy * gy + lyz * gz,
                                      lxz * gx + lyz * gy + lzz * gz)
                    elif two_d:
                        lxy = 0.5 * (lxyi + lxyj)
                        lyy = 0.5 * (lyyi + lyyj)
                        gx, gy = lxx * gx + lxy * gy, lxy * gx + lyy * gy
                    else:
                        gx *= lxx
                vxj, vyj, vzj = vector(v, j, dim)
                dvx = vxi - vxj
                dvy = vyi - vyj
                vdotx = dvx * dx + dvy * dy
                dvz = 0.0
                if three_d:
                    dvz = vzi - vzj
                    vdotx += dvz * dz
                pij = 0.0
                side = 0.0  # i's share of pij (axisymmetric runs: see ``hoop_sums``)
                if vdotx < 0.0:
                    mu = hij * vdotx / (r2 + eps * hij * hij)
                    cbar = 0.5 * (ci + c[j])
                    visc = -alpha * cbar * mu + beta * mu * mu
                    if hoop_sums is None:
                        pij = visc / (0.5 * (rhoi + rho[j]))
                    else:
                        side = 0.5 * visc / rhoi
                        pij = side + 0.5 * visc / rho[j]
                    if -mu > mmax:
                        mmax = -mu
                mj = m[j]
                split = False  # True: w outside [0, 1] reaches the stress term only
                mk = mj  # m_j times the weight of the other terms
                if group is not None or damage is not None:
                    gj = group[j] if group is not None else -1
                    cross = gi >= 0 and gj >= 0 and gi != gj
                    failed = False
                    if damage is not None:
                        failed = damage[i] >= 1.0 or damage[j] >= 1.0
                    if cross or failed:
                        tense = in_tension(criterion, i, j, dx / r, dy / r, dz / r, vdotx, sig,
                                           rho, p, dim)
                        w = pair_weight(tense, gi, gj, weights, objects, failed)
                        if stress_only and (w < 0.0 or w > 1.0):
                            split = True
                            mk = m[j] * clipped(w)
                        mj *= w
                        if not split:
                            mk = mj
                        if cross:
                            stats[o, gj, CROSS] += 1
                            if tense:
                                stats[o, gj, TENSION] += 1
                            if w == 0.0:
                                stats[o, gj, CUT] += 1
                            elif w != 1.0:
                                stats[o, gj, PARTIAL] += 1
                ratio = 1.0  # axisymmetry: rho_i / rho_j, see ``hoop_sums``
                if hoop_sums is not None:
                    ratio = rhoi / rho[j]
                if sig is not None:
                    sxxj, sxyj, sxzj, syyj, syzj, szzj = symmetric(sig, j, dim)
                    if hoop_sums is not None:
                        sxx = sxxi * ratio + sxxj / ratio
                        sxy = sxyi * ratio + sxyj / ratio
                        syy = syyi * ratio + syyj / ratio
                    else:
                        sxx = sxxi + sxxj
                        sxy = sxyi + sxyj
                        syy = syyi + syyj
                    sxz = sxzi + sxzj
                    syz = syzi + syzj
                    szz = szzi + szzj
                else:
                    rhoj = rho[j]
                    sxx = sxxi * ratio - p[j] / (rhoj * rhoj) / ratio
                    sxy = sxz = syz = 0.0
                    syy = szz = sxx
                rxx = rxy = rxz = ryy = ryz = rzz = 0.0
                if R is not None:
                    f = kernel_wq(kernel, q, 1.0, dim) * iw_dp  # W_ij / W(dp), a function of q
                    fn = (f * f) * (f * f) if an == 4.0 else f ** an  # pow is slow
                    rxxj, rxyj, rxzj, ryyj, ryzj, rzzj = symmetric(R, j, dim)
                    rxx = fn * (rxxi + rxxj)
                    rxy = fn * (rxyi + rxyj)
                    ryy = fn * (ryyi + ryyj)
                    work = rxx * dvx * gx + rxy * (dvx * gy + dvy * gx) + ryy * dvy * gy
                    if three_d:
                        rxz = fn * (rxzi + rxzj)
                        ryz = fn * (ryzi + ryzj)
                        rzz = fn * (rzzi + rzzj)
                        work += (rxz * (dvx * gz + dvz * gx) + ryz * (dvy * gz + dvz * gy)
                                 + rzz * dvz * gz)
                    qrep += mk * work
                if split:
                    fx = mj * (sxx * gx + sxy * gy) + mk * ((rxx - pij) * gx + rxy * gy)
                    fy = mj * (sxy * gx + syy * gy) + mk * (rxy * gx + (ryy - pij) * gy)
                    if three_d:
                        fx += mj * sxz * gz + mk * rxz * gz
                        fy += mj * syz * gz + mk * ryz * gz
                        az += (mj * (sxz * gx + syz * gy + szz * gz)
                               + mk * (rxz * gx + ryz * gy + (rzz - pij) * gz))
                else:
                    if R is not None:
                        sxx += rxx
                        sxy += rxy
                        syy += ryy
                        if three_d:
                            sxz += rxz
                            syz += ryz
                            szz += rzz
                    fx = mj * ((sxx - pij) * gx + sxy * gy)
                    fy = mj * (sxy * gx + (syy - pij) * gy)
                    if three_d:
                        fx += mj * sxz * gz
                        fy += mj * syz * gz
                        az += mj * (sxz * gx + syz * gy + (szz - pij) * gz)
                ax += fx
                ay += fy
                if hoop_sums is not None:
                    er += m[j] * (1.0 - ratio) * gx
                    eq += mk * side * gx
                vg = dvx * gx + dvy * gy
                if three_d:
                    vg += dvz * gz
                qvisc += mk * pij * vg
                vj = mk / rho[j]
                mt = mj * ratio  # the energy's weight: i's stress over its strain rate's
                if sig is not None or grad is not None:
                    txx += mt * dvx * gx
                    txy += mt * dvx * gy
                    tyx += mt * dvy * gx
                    tyy += mt * dvy * gy
                    gxx -= vj * dvx * gx
                    gxy -= vj * dvx * gy
                    gyx -= vj * dvy * gx
                    gyy -= vj * dvy * gy
                    if three_d:
                        txz += mj * dvx * gz
                        tyz += mj * dvy * gz
                        tzx += mj * dvz * gx
                        tzy += mj * dvz * gy
                        tzz += mj * dvz * gz
                        gxz -= vj * dvx * gz
                        gyz -= vj * dvy * gz
                        gzx -= vj * dvz * gx
                        gzy -= vj * dvz * gy
                        gzz -= vj * dvz * gz
                else:  # a fluid needs only the traces, held in txx and gxx
                    txx += mt * vg
                    gxx -= vj * vg
        dv[o, 0] = ax
        if two_d:
            dv[o, 1] = ay
        if three_d:
            dv[o, 2] = az
        if sig is not None or grad is not None:
            work = sxxi * txx + sxyi * (txy + tyx) + syyi * tyy
            if three_d:
                work += sxzi * (txz + tzx) + syzi * (tyz + tzy) + szzi * tzz
            de[o] = -work + 0.5 * (qvisc - qrep)
        else:  # sigma = -P I: the work is -(P/rho^2) times the trace
            de[o] = -sxxi * txx + 0.5 * (qvisc - qrep)
        if continuity:
            div = gxx + gyy
            if three_d:
                div += gzz
            drho[o] = -rhoi * div
        if grad is not None:
            grad[o, 0, 0] = gxx
            if two_d:
                grad[o, 0, 1] = gxy
                grad[o, 1, 0] = gyx
                grad[o, 1, 1] = gyy
            if three_d:
                grad[o, 0, 2] = gxz
                grad[o, 1, 2] = gyz
                grad[o, 2, 0] = gzx
                grad[o, 2, 1] = gzy
                grad[o, 2, 2] = gzz
        if hoop_sums is not None:
            hoop_sums[o, 0] = er
            hoop_sums[o, 1] = eq
        nn[o] = count
        mumax[o] = mmax


@njit(cache=True, parallel=True)
def kernel_sum(x, v, m, h, rho, p, sig, group, damage, kernel, lo, size, nc, start, order,
               hnear, coupling, rho_sum, nn):
    """``rho_sum_i = sum_j w_ij m_j W_ij`` (self term included; density method ``sum_mW``)
    and the neighbour count ``nn_i`` (``j != i`` within the pair support ``2 h_ij``).
    ``sig``, ``group``, ``damage`` and ``coupling`` are as in ``pair_rates``.

    The tension test of ``w_ij`` reads ``rho``, ``p`` and ``sig`` of the last evaluation
    (the density must be known before the pressure), so ``rho_sum`` must be another array.
    """
    n = x.shape[0]
    dim = len(nc)  # compile-time, as in pair_rates
    weights, objects, criterion = coupling.weights, coupling.objects, coupling.criterion
    for i in prange(n):
        ui = np.uint64(i)
        gi = group[i] if group is not None else -1
        xi, yi, zi = vector(x, i, dim)
        hi = h[i]
        acc = m[i] * kernel_w(kernel, 0.0, hi, dim)
        count = 0
        reach = search_radius(xi, yi, zi, hi, lo, size, nc, hnear)
        block = rows_around(yi, zi, reach, lo, size, nc)
        for row in range(block[2]):
            first, end = row_range(row, block, xi, yi, zi, reach, lo, size, nc, start)
            for k in range(first, end):
                j = np.uint64(order[k])  # unsigned: no wraparound on the loads (pair_rates)
                if j == ui:
                    continue
                xj, yj, zj = vector(x, j, dim)
                dx = xi - xj
                dy = yi - yj
                r2 = dx * dx + dy * dy
                dz = 0.0
                if dim > 2:
                    dz = zi - zj
                    r2 += dz * dz
                hij = 0.5 * (hi + h[j])
                rs = SUPPORT * hij
                if r2 < rs * rs:
                    r = np.sqrt(r2)
                    mj = m[j]
                    if (group is not None or damage is not None) and r > 0.0:
                        gj = group[j] if group is not None else -1
                        cross = gi >= 0 and gj >= 0 and gi != gj
                        failed = False
                        if damage is not None:
                            failed = damage[i] >= 1.0 or damage[j] >= 1.0
                        if cross or failed:
                            vxi, vyi, vzi = vector(v, i, dim)
                            vxj, vyj, vzj = vector(v, j, dim)
                            vdotx = (vxi - vxj) * dx + (vyi - vyj) * dy
                            if dim > 2:
                                vdotx += (vzi - vzj) * dz
                            tense = in_tension(criterion, i, j, dx / r, dy / r, dz / r, vdotx,
                                               sig, rho, p, dim)
                            w = pair_weight(tense, gi, gj, weights, objects, failed)
                            mj *= clipped(w) if coupling.stress_only else w
                    acc += mj * kernel_w(kernel, r, hij, dim)
                    count += 1
        rho_sum[i] = acc
        nn[i] = count
