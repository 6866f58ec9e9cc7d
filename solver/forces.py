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
5). Vectors and tensors are held in scalars, so the loop allocates nothing.
Physics a scene does not use arrives as ``None`` and is compiled out (docs/choices.md,
"Neighbour search and memory locality").
"""

import numpy as np
from numba import njit, prange

from .coupling import CROSS, CUT, PARTIAL, TENSION, clipped, in_tension, pair_weight
from .kernels import SUPPORT, kernel_dwq, kernel_w, kernel_wq
from .neighbours import col_span, row_span, search_radius


@njit(cache=True, parallel=True)
def pair_rates(x, v, m, rho, h, p, c, sig, R, L, group, damage, continuity, kernel,
               alpha, beta, eps, lo, size, ncx, ncy, start, order, hnear, coupling, astress,
               dv, drho, de, grad, nn, mumax, stats):
    """Fill the rates of all particles. The inputs are in cell order (particles
    ``start[c]`` to ``start[c + 1] - 1`` lie in cell c; ``ordering.py`` puts them so); the
    rates of the a-th are written to row ``order[a]``, its row in the particles' own order
    (a permutation: each iteration writes rows no other does).

    ``c`` is the bulk sound speed (for the viscosity). ``sig`` is ``sigma / rho^2`` per
    particle (N, dim, dim), or ``None`` for a fluid (the stress is ``-P I``). ``grad``
    (N, dim, dim or ``None``) receives ``G_i^ab = sum_j (m_j/rho_j) (v_j - v_i)^a
    dW_ij/dx_i^b``. ``drho`` is written only when ``continuity``. ``stats[i, b]`` (read
    only with ``group``) counts i's neighbours in group b: all, in tension, cut (w = 0),
    partial (w != 0, 1). ``R`` is the artificial stress of ``artificial_stress.py`` and
    ``astress = (n, 1 / w_dp)`` its exponent and the inverse of ``W(1/h_inp, 1)``,
    the kernel at one spacing for unit h. ``L`` (cell order, or ``None``) is the gradient
    correction of ``correction.py``: every pair term then uses ``(L_i + L_j)/2 grad W_ij``.
    """
    n, dim = x.shape
    two_d = dim > 1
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
        xi = x[i, 0]
        yi = x[i, 1] if two_d else 0.0
        vxi = v[i, 0]
        vyi = v[i, 1] if two_d else 0.0
        hi = h[i]
        rhoi = rho[i]
        ci = c[i]
        if sig is not None:
            sxxi = sig[i, 0, 0]
            sxyi = sig[i, 0, 1] if two_d else 0.0
            syyi = sig[i, 1, 1] if two_d else 0.0
        else:
            sxxi = -p[i] / (rhoi * rhoi)
            sxyi = 0.0
            syyi = sxxi
        if R is not None:
            rxxi = R[i, 0, 0]
            rxyi = R[i, 0, 1] if two_d else 0.0
            ryyi = R[i, 1, 1] if two_d else 0.0
        if L is not None:
            lxxi = L[i, 0, 0]
            lxyi = L[i, 0, 1] if two_d else 0.0
            lyyi = L[i, 1, 1] if two_d else 0.0
        ax = 0.0
        ay = 0.0
        txx = 0.0
        txy = 0.0
        tyx = 0.0
        tyy = 0.0
        gxx = 0.0
        gxy = 0.0
        gyx = 0.0
        gyy = 0.0
        qvisc = 0.0
        qrep = 0.0
        count = 0
        mmax = 0.0
        reach = search_radius(xi, yi, hi, lo, size, ncx, ncy, hnear)
        ky0, ky1 = row_span(yi, reach, lo, size, ncy)
        for ky in range(ky0, ky1 + 1):
            kx0, kx1 = col_span(ky, xi, yi, reach, lo, size, ncx, ncy)
            row = ky * ncx  # a row's cells are contiguous in cell order
            # j unsigned: numba then drops the negative-index wraparound from each load
            for j in range(np.uint64(start[row + kx0]), np.uint64(start[row + kx1 + 1])):
                if j == ui:
                    continue
                dx = xi - x[j, 0]
                dy = yi - x[j, 1] if two_d else 0.0
                r2 = dx * dx + dy * dy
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
                if L is not None:  # symmetric in i and j: G_ij stays antisymmetric
                    lxx = 0.5 * (lxxi + L[j, 0, 0])
                    if two_d:
                        lxy = 0.5 * (lxyi + L[j, 0, 1])
                        lyy = 0.5 * (lyyi + L[j, 1, 1])
                        gx, gy = lxx * gx + lxy * gy, lxy * gx + lyy * gy
                    else:
                        gx *= lxx
                dvx = vxi - v[j, 0]
                dvy = vyi - v[j, 1] if two_d else 0.0
                vdotx = dvx * dx + dvy * dy
                pij = 0.0
                if vdotx < 0.0:
                    mu = hij * vdotx / (r2 + eps * hij * hij)
                    cbar = 0.5 * (ci + c[j])
                    pij = (-alpha * cbar * mu + beta * mu * mu) / (0.5 * (rhoi + rho[j]))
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
                        tense = in_tension(criterion, i, j, dx / r, dy / r, vdotx, sig,
                                           rho, p, two_d)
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
                if sig is not None:
                    sxx = sxxi + sig[j, 0, 0]
                    sxy = sxyi + (sig[j, 0, 1] if two_d else 0.0)
                    syy = syyi + (sig[j, 1, 1] if two_d else 0.0)
                else:
                    rhoj = rho[j]
                    sxx = sxxi - p[j] / (rhoj * rhoj)
                    sxy = 0.0
                    syy = sxx
                rxx = 0.0
                rxy = 0.0
                ryy = 0.0
                if R is not None:
                    f = kernel_wq(kernel, q, 1.0, dim) * iw_dp  # W_ij / W(dp), a function of q
                    fn = (f * f) * (f * f) if an == 4.0 else f ** an  # pow is slow
                    rxx = fn * (rxxi + R[j, 0, 0])
                    rxy = fn * (rxyi + R[j, 0, 1]) if two_d else 0.0
                    ryy = fn * (ryyi + R[j, 1, 1]) if two_d else 0.0
                    qrep += mk * (rxx * dvx * gx + rxy * (dvx * gy + dvy * gx)
                                  + ryy * dvy * gy)
                if split:
                    ax += mj * (sxx * gx + sxy * gy) + mk * ((rxx - pij) * gx + rxy * gy)
                    ay += mj * (sxy * gx + syy * gy) + mk * (rxy * gx + (ryy - pij) * gy)
                else:
                    if R is not None:
                        sxx += rxx
                        sxy += rxy
                        syy += ryy
                    ax += mj * ((sxx - pij) * gx + sxy * gy)
                    ay += mj * (sxy * gx + (syy - pij) * gy)
                vg = dvx * gx + dvy * gy
                qvisc += mk * pij * vg
                vj = mk / rho[j]
                if sig is not None or grad is not None:
                    txx += mj * dvx * gx
                    txy += mj * dvx * gy
                    tyx += mj * dvy * gx
                    tyy += mj * dvy * gy
                    gxx -= vj * dvx * gx
                    gxy -= vj * dvx * gy
                    gyx -= vj * dvy * gx
                    gyy -= vj * dvy * gy
                else:  # a fluid needs only the traces, held in txx and gxx
                    txx += mj * vg
                    gxx -= vj * vg
        dv[o, 0] = ax
        if two_d:
            dv[o, 1] = ay
        if sig is not None or grad is not None:
            de[o] = -(sxxi * txx + sxyi * (txy + tyx) + syyi * tyy) + 0.5 * (qvisc - qrep)
        else:  # sigma = -P I: the work is -(P/rho^2) times the trace
            de[o] = -sxxi * txx + 0.5 * (qvisc - qrep)
        if continuity:
            drho[o] = -rhoi * (gxx + gyy)
        if grad is not None:
            grad[o, 0, 0] = gxx
            if two_d:
                grad[o, 0, 1] = gxy
                grad[o, 1, 0] = gyx
                grad[o, 1, 1] = gyy
        nn[o] = count
        mumax[o] = mmax


@njit(cache=True, parallel=True)
def kernel_sum(x, v, m, h, rho, p, sig, group, damage, kernel, lo, size, ncx, ncy, start,
               order, hnear, coupling, rho_sum, nn):
    """``rho_sum_i = sum_j w_ij m_j W_ij`` (self term included; density method ``sum_mW``)
    and the neighbour count ``nn_i`` (``j != i`` within the pair support ``2 h_ij``).
    ``sig``, ``group``, ``damage`` and ``coupling`` are as in ``pair_rates``.

    The tension test of ``w_ij`` reads ``rho``, ``p`` and ``sig`` of the last evaluation
    (the density must be known before the pressure), so ``rho_sum`` must be another array.
    """
    n, dim = x.shape
    two_d = dim > 1
    weights, objects, criterion = coupling.weights, coupling.objects, coupling.criterion
    for i in prange(n):
        ui = np.uint64(i)
        gi = group[i] if group is not None else -1
        xi = x[i, 0]
        yi = x[i, 1] if two_d else 0.0
        hi = h[i]
        acc = m[i] * kernel_w(kernel, 0.0, hi, dim)
        count = 0
        reach = search_radius(xi, yi, hi, lo, size, ncx, ncy, hnear)
        ky0, ky1 = row_span(yi, reach, lo, size, ncy)
        for ky in range(ky0, ky1 + 1):
            kx0, kx1 = col_span(ky, xi, yi, reach, lo, size, ncx, ncy)
            row = ky * ncx  # a row's cells are contiguous in cell order
            for k in range(start[row + kx0], start[row + kx1 + 1]):
                j = np.uint64(order[k])  # unsigned: no wraparound on the loads (pair_rates)
                if j == ui:
                    continue
                dx = xi - x[j, 0]
                dy = yi - x[j, 1] if two_d else 0.0
                r2 = dx * dx + dy * dy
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
                            vdotx = (v[i, 0] - v[j, 0]) * dx
                            if two_d:
                                vdotx += (v[i, 1] - v[j, 1]) * dy
                            tense = in_tension(criterion, i, j, dx / r, dy / r, vdotx, sig,
                                               rho, p, two_d)
                            w = pair_weight(tense, gi, gj, weights, objects, failed)
                            mj *= clipped(w) if coupling.stress_only else w
                    acc += mj * kernel_w(kernel, r, hij, dim)
                    count += 1
        rho_sum[i] = acc
        nn[i] = count
