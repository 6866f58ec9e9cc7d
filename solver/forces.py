"""The SPH pair sums of MODEL.md section 2, in gather form.

One parallel pass over particles ``i`` visits each neighbour ``j`` and accumulates, for
``i`` only (no write races): the momentum rate, the energy rate, the velocity gradient
(from which the continuity rate, the strain rate and the spin follow), the neighbour
count and the largest viscous ``|mu_ij|`` (for the time step). Every pair term is
antisymmetric (momentum) or symmetric (the rest) in i and j, so the sums conserve mass,
momentum and energy to round-off.

Every pair term is multiplied by the pair weight ``w_ij`` of ``coupling.py`` (through
``m_j w_ij``); a scene without groups or failure never evaluates it, and ``w = 1`` is an
exact multiplication, so factor 0 reproduces a welded run bit for bit.

Vectors and tensors are held in scalars (x and y parts), so the loop allocates nothing;
in 1D the y parts are zero. Coordinates are ``x[:, :dim]`` with dim 1 or 2.

``links`` bundles the coupling inputs ``(group, factors, damage, objects, cut_damaged,
criterion)``: the group index of each particle (N rows when the scene has two or more
groups, else none; -1 for no group), the factor table ``F[a, b]``, the damage of each
particle (N rows with a failure model, else none), whether group disconnects apply,
whether damage disconnects apply, and the tension criterion code.
"""

import numpy as np
from numba import njit, prange

from .coupling import CROSS, CUT, PARTIAL, TENSION, in_tension, pair_weight
from .kernels import SUPPORT, kernel_dwq, kernel_w, kernel_wq
from .neighbours import col_span, row_span


@njit(cache=True, parallel=True)
def pair_rates(x, v, m, rho, h, p, c, sig, strength, continuity, kernel,
               alpha, beta, eps, lo, size, ncx, ncy, start, order, links, astress,
               dv, drho, de, grad, nn, mumax, stats):
    """Fill the rates of all particles.

    ``c`` is the bulk sound speed (for the viscosity). ``sig`` is ``sigma / rho^2`` per particle (N, dim, dim) when ``strength``; otherwise
    the stress is ``-P I`` and ``sig`` is not read. ``grad`` (N, dim, dim) receives
    ``G_i^ab = sum_j (m_j/rho_j) (v_j - v_i)^a dW_ij/dx_i^b`` when it has N rows.
    ``drho`` is written only when ``continuity``. ``stats[i, b]`` (N rows with groups)
    counts i's neighbours in group b: all, in tension, cut (w = 0), partial (w != 0, 1).
    ``astress`` is ``(R, n, w_dp)`` of ``artificial_stress.py`` (``R`` with zero rows: off;
    ``w_dp = W(1/h_inp, 1)``, the kernel at one spacing for unit h).
    """
    n, dim = x.shape
    two_d = dim > 1
    keep_grad = grad.shape[0] == n
    group, factors, damage, objects, cut_damaged, criterion = links
    grouped = group.shape[0] == n
    dmg = cut_damaged and damage.shape[0] == n
    R, an, w_dp = astress
    repel = R.shape[0] == n
    full = strength or keep_grad  # else a fluid needs only the divergence of v
    hmax = h.max()
    for i in prange(n):
        gi = group[i] if grouped else -1
        if grouped:
            stats[i, :, :] = 0
        xi = x[i, 0]
        yi = x[i, 1] if two_d else 0.0
        vxi = v[i, 0]
        vyi = v[i, 1] if two_d else 0.0
        hi = h[i]
        rhoi = rho[i]
        ci = c[i]
        if strength:
            sxxi = sig[i, 0, 0]
            sxyi = sig[i, 0, 1] if two_d else 0.0
            syyi = sig[i, 1, 1] if two_d else 0.0
        else:
            sxxi = -p[i] / (rhoi * rhoi)
            sxyi = 0.0
            syyi = sxxi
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
        reach = 0.5 * SUPPORT * (hi + hmax)
        ky0, ky1 = row_span(yi, reach, lo, size, ncy)
        for ky in range(ky0, ky1 + 1):
            kx0, kx1 = col_span(ky, xi, yi, reach, lo, size, ncx, ncy)
            for kx in range(kx0, kx1 + 1):
                cell = ky * ncx + kx
                for k in range(start[cell], start[cell + 1]):
                    j = order[k]
                    if j == i:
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
                    if grouped or dmg:
                        gj = group[j] if grouped else -1
                        cross = gi >= 0 and gj >= 0 and gi != gj
                        failed = dmg and (damage[i] >= 1.0 or damage[j] >= 1.0)
                        if cross or failed:
                            tense = in_tension(criterion, i, j, dx / r, dy / r, vdotx, sig,
                                               rho, p, strength, two_d)
                            w = pair_weight(tense, gi, gj, factors, objects, failed)
                            mj *= w
                            if cross:
                                stats[i, gj, CROSS] += 1
                                if tense:
                                    stats[i, gj, TENSION] += 1
                                if w == 0.0:
                                    stats[i, gj, CUT] += 1
                                elif w != 1.0:
                                    stats[i, gj, PARTIAL] += 1
                    if strength:
                        sxx = sxxi + sig[j, 0, 0]
                        sxy = sxyi + (sig[j, 0, 1] if two_d else 0.0)
                        syy = syyi + (sig[j, 1, 1] if two_d else 0.0)
                    else:
                        rhoj = rho[j]
                        sxx = sxxi - p[j] / (rhoj * rhoj)
                        sxy = 0.0
                        syy = sxx
                    if repel:
                        hd = hij if dim == 1 else hij * hij
                        f = kernel_wq(kernel, q, ih, dim) * hd / w_dp
                        fn = (f * f) * (f * f) if an == 4.0 else f ** an  # pow is slow
                        rxx = fn * (R[i, 0, 0] + R[j, 0, 0])
                        rxy = fn * (R[i, 0, 1] + R[j, 0, 1]) if two_d else 0.0
                        ryy = fn * (R[i, 1, 1] + R[j, 1, 1]) if two_d else 0.0
                        sxx += rxx
                        sxy += rxy
                        syy += ryy
                        qrep += mj * (rxx * dvx * gx + rxy * (dvx * gy + dvy * gx)
                                      + ryy * dvy * gy)
                    ax += mj * ((sxx - pij) * gx + sxy * gy)
                    ay += mj * (sxy * gx + (syy - pij) * gy)
                    vg = dvx * gx + dvy * gy
                    qvisc += mj * pij * vg
                    vj = mj / rho[j]
                    if full:
                        txx += mj * dvx * gx
                        txy += mj * dvx * gy
                        tyx += mj * dvy * gx
                        tyy += mj * dvy * gy
                        gxx -= vj * dvx * gx
                        gxy -= vj * dvx * gy
                        gyx -= vj * dvy * gx
                        gyy -= vj * dvy * gy
                    else:  # the traces only, held in txx and gxx
                        txx += mj * vg
                        gxx -= vj * vg
        dv[i, 0] = ax
        if two_d:
            dv[i, 1] = ay
        if full:
            de[i] = -(sxxi * txx + sxyi * (txy + tyx) + syyi * tyy) + 0.5 * (qvisc - qrep)
        else:  # sigma = -P I: the work is -(P/rho^2) times the trace
            de[i] = -sxxi * txx + 0.5 * (qvisc - qrep)
        if continuity:
            drho[i] = -rhoi * (gxx + gyy)
        if keep_grad:
            grad[i, 0, 0] = gxx
            if two_d:
                grad[i, 0, 1] = gxy
                grad[i, 1, 0] = gyx
                grad[i, 1, 1] = gyy
        nn[i] = count
        mumax[i] = mmax


@njit(cache=True, parallel=True)
def kernel_sum(x, v, m, h, rho, p, sig, strength, kernel, lo, size, ncx, ncy, start, order,
               links, rho_sum, nn):
    """``rho_sum_i = sum_j w_ij m_j W_ij`` (self term included; density method ``sum_mW``)
    and the neighbour count ``nn_i`` (``j != i`` within the pair support ``2 h_ij``).

    The tension test of ``w_ij`` reads ``rho``, ``p`` and ``sig`` of the last evaluation
    (the density must be known before the pressure), so ``rho_sum`` must be another array.
    """
    n, dim = x.shape
    two_d = dim > 1
    group, factors, damage, objects, cut_damaged, criterion = links
    grouped = group.shape[0] == n
    dmg = cut_damaged and damage.shape[0] == n
    hmax = h.max()
    for i in prange(n):
        gi = group[i] if grouped else -1
        xi = x[i, 0]
        yi = x[i, 1] if two_d else 0.0
        hi = h[i]
        acc = m[i] * kernel_w(kernel, 0.0, hi, dim)
        count = 0
        reach = 0.5 * SUPPORT * (hi + hmax)
        ky0, ky1 = row_span(yi, reach, lo, size, ncy)
        for ky in range(ky0, ky1 + 1):
            kx0, kx1 = col_span(ky, xi, yi, reach, lo, size, ncx, ncy)
            for kx in range(kx0, kx1 + 1):
                cell = ky * ncx + kx
                for k in range(start[cell], start[cell + 1]):
                    j = order[k]
                    if j == i:
                        continue
                    dx = xi - x[j, 0]
                    dy = yi - x[j, 1] if two_d else 0.0
                    r2 = dx * dx + dy * dy
                    hij = 0.5 * (hi + h[j])
                    rs = SUPPORT * hij
                    if r2 < rs * rs:
                        r = np.sqrt(r2)
                        mj = m[j]
                        if (grouped or dmg) and r > 0.0:
                            gj = group[j] if grouped else -1
                            cross = gi >= 0 and gj >= 0 and gi != gj
                            failed = dmg and (damage[i] >= 1.0 or damage[j] >= 1.0)
                            if cross or failed:
                                vdotx = (v[i, 0] - v[j, 0]) * dx
                                if two_d:
                                    vdotx += (v[i, 1] - v[j, 1]) * dy
                                tense = in_tension(criterion, i, j, dx / r, dy / r, vdotx, sig,
                                                   rho, p, strength, two_d)
                                mj *= pair_weight(tense, gi, gj, factors, objects, failed)
                        acc += mj * kernel_w(kernel, r, hij, dim)
                        count += 1
        rho_sum[i] = acc
        nn[i] = count
