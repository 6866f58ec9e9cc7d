"""The SPH pair sums of docs/model.md section 2, each neighbour pair computed once.

The particles, in cell order, are split into one chunk of consecutive particles per
accumulator (``acc``, one per thread). A chunk visits, for each of its particles i, the
neighbours j that come after i in cell order, computes the pair's terms once and adds
them to the rows of both i and j in its own accumulator: Newton's third law, as
molecular dynamics codes use half neighbour lists. No two threads write the same memory,
and a second pass sums each particle's rows over the chunks in chunk order, so the rates
are deterministic for a given number of chunks (threads); they differ between thread
counts at round-off. The sums are: the momentum rate, the
energy rate, the velocity gradient (from which the continuity rate, the strain rate and
the spin follow), the neighbour count and the largest viscous ``|mu_ij|`` (for the time
step). Every pair term is antisymmetric (momentum) or symmetric (the rest) in i and j, so
the sums conserve mass, momentum and energy to round-off.

Every pair term is multiplied by the pair weight ``w_ij`` of ``coupling.py``; with
``stress_only`` a weight outside [0, 1] multiplies only the stress force and its work,
and the other terms take it held in [0, 1] (docs/model.md section 5). Vectors and
tensors are held in scalars padded to three dimensions (``components.py``), so the loop
allocates nothing and serves 1, 2 and 3 dimensions. Physics a scene does not use arrives
as ``None`` and is compiled out (docs/choices.md, "Neighbour search and memory locality").
Each chunk's pass is a function of its own (``_pair_chunk``, ``_kernel_sum_chunk``) called
from a small parallel loop: numba's parfor passes take compile time by the size of the
loop's body, and this halves the compilation of a variant. Both chunk passes let LLVM
fuse multiplies and adds (``fastmath={"contract"}``, 8 % of the pair pass; it assumes
nothing of NaN or infinity, which the stability checks need), so that they decide
``r < 2 h_ij`` with the same roundings: on a lattice whose neighbours lie exactly at the
support's edge, a fused ``r^2`` and an unfused one can disagree there.
"""

import numpy as np
from numba import njit, prange

from .coupling import (CROSS, CUT, NSTATS, PARTIAL, TENSION, clipped, in_tension, pair_kind,
                       pair_weight)
from .kernels import SUPPORT, kernel_dwq, kernel_w, kernel_wq
from .components import difference, dot, symmetric, vector
from .neighbours import chunk, row_range, rows_around, search_radius, writers


@njit(cache=True, inline="always")  # inlined: the pair loop's columns fold to constants
def columns(dim, tensor, hoop, ngroups):
    """The columns of an accumulator row of ``pair_rates``: the momentum rate (``dim``),
    the energy rate, the velocity gradient (``dim`` x ``dim`` row by row with ``tensor``,
    else its trace alone), the two hoop sums (with ``hoop``), the neighbour count, the
    largest ``|mu|`` and the pair counts of each other group (``NSTATS`` each); as the
    first column of each and the row's width."""
    energy = dim
    gradient = energy + 1
    hoop_sums = gradient + (dim * dim if tensor else 1)
    count = hoop_sums + (2 if hoop else 0)
    mu = count + 1
    stats = mu + 1
    return 0, energy, gradient, hoop_sums, count, mu, stats, stats + NSTATS * ngroups


@njit(cache=True, parallel=True)
def pair_rates(x, v, m, rho, h, p, c, sig, R, L, rings, group, damage, continuity, kernel,
               alpha, beta, eps, lo, size, nc, start, order, hnear, coupling, astress,
               acc, dv, drho, de, grad, hoop_sums, nn, mumax, stats):
    """Fill the rates of all particles. The inputs are in cell order (particles
    ``start[c]`` to ``start[c + 1] - 1`` lie in cell c; ``ordering.py`` puts them so); the
    rates of the a-th are written to row ``order[a]``, its row in the particles' own order.
    ``acc`` (chunks, N, width of ``columns``) is the chunks' accumulators.

    ``c`` is the bulk sound speed (for the viscosity). ``sig`` is ``sigma / rho^2`` per
    particle (N, dim, dim), or ``None`` for a fluid (the stress is ``-P I``). ``grad``
    (N, dim, dim or ``None``) receives ``G_i^ab = sum_j (m_j/rho_j) (v_j - v_i)^a
    dW_ij/dx_i^b``. ``drho`` is written only when ``continuity``. ``hoop_sums`` (N, 2, or
    ``None``) is for axisymmetric runs (``axisymmetry.py``), where ``rho`` is the area
    density eta and ``rings`` (N, 2) holds each ring's pair radius s and 1/r; a pair's
    weight on i is ``k_i = (s_i + s_j) / (2 r_i)``. The kinematics (``grad``, ``drho``)
    are the plane's with the areas ``m_j / rho_j`` times ``k_i``, and the stress terms
    their work partners: ``sig_i k_i rho_i / rho_j + sig_j k_j rho_j / rho_i`` in the
    force and ``sig_i k_i rho_i / rho_j`` in i's work, so that the forces are those the
    stored energy implies (docs/choices.md, "Axisymmetric runs"). ``hoop_sums`` receives
    ``sum_j (m_j / rho_j) 2 (k_i - 1) dW_ij/dx_i``, the pair sums' 1/r (their radial
    force on a uniform stress beyond the plane's), and the radial force of i's share of
    the viscosity, whose viscous pressure takes ``q_ij (k_j / rho_i + k_i / rho_j) / 2``
    so that each share is one particle's.
    ``stats[i, b]`` (read only with ``group``) counts i's neighbours in group b: all, in
    tension, cut (w = 0), partial (w != 0, 1). ``R`` is the artificial stress of
    ``artificial_stress.py`` and ``astress = (n, 1 / w_dp)`` its exponent and the
    inverse of ``W(1/h_inp, 1)``, the kernel at one spacing for unit h. ``L`` (cell
    order, or ``None``) is the gradient correction of ``correction.py``: every pair term
    then uses ``(L_i + L_j)/2 grad W_ij``.
    """
    for t in prange(acc.shape[0]):  # t as int64: a prange index is unsigned in the loop
        _pair_chunk(np.int64(t), x, v, m, rho, h, p, c, sig, R, L, rings, group, damage,
                    kernel, alpha, beta, eps, lo, size, nc, start, hnear, coupling, astress,
                    acc, grad, hoop_sums, stats)
    for i in prange(x.shape[0]):
        _sum_chunks(np.int64(i), nc, sig, group, continuity, rho, acc, order, dv, drho, de,
                    grad, hoop_sums, nn, mumax, stats)


@njit(cache=True, fastmath={"contract"})
def _pair_chunk(t, x, v, m, rho, h, p, c, sig, R, L, rings, group, damage, kernel, alpha,
                beta, eps, lo, size, nc, start, hnear, coupling, astress, acc, grad,
                hoop_sums, stats):
    """Chunk t of ``pair_rates``: its particles' pairs, into ``acc[t]``. A function of its
    own, so that the parallel loop stays small: numba's parfor passes take compile time
    by the size of the loop's body."""
    n = x.shape[0]
    dim = len(nc)  # a compile-time constant: the branches on it fold away
    two_d = dim > 1
    three_d = dim > 2
    tensor = sig is not None or grad is not None
    weights, objects, criterion = coupling.weights, coupling.objects, coupling.criterion
    stress_only = coupling.stress_only
    an, iw_dp = astress
    nchunks = acc.shape[0]
    ngroups = stats.shape[1] if group is not None else 0
    A, E, G, HS, NN, MU, ST, width = columns(dim, tensor, hoop_sums is not None, ngroups)
    begin, end_i = chunk(t, nchunks, n)
    buf = acc[t]
    for a in range(begin, n):  # rows before ``begin`` this chunk never writes
        for k in range(width):
            buf[a, k] = 0.0
    for i in range(begin, end_i):
        gi = -1
        if group is not None:
            gi = group[i]
        xi, yi, zi = vector(x, i, dim)
        vxi, vyi, vzi = vector(v, i, dim)
        hi = h[i]
        rhoi = rho[i]
        ci = c[i]
        mi = m[i]
        areai = mi / rhoi  # i's area (volume) in j's kinematics
        if rings is not None:
            pradi, iri = rings[i, 0], rings[i, 1]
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
        dei = 0.0
        gxx = gxy = gxz = gyx = gyy = gyz = gzx = gzy = gzz = 0.0
        er = eq = 0.0
        count = 0
        mmax = 0.0
        reach = search_radius(xi, yi, zi, hi, lo, size, nc, hnear)
        block = rows_around(yi, zi, reach, lo, size, nc)
        for row in range(block[2]):
            first, end = row_range(row, block, xi, yi, zi, reach, lo, size, nc, start)
            # j unsigned: numba then drops the negative-index wraparound from each load
            for j in range(np.uint64(max(first, i + 1)), np.uint64(end)):
                dx, dy, dz = difference(xi, yi, zi, x, j, dim)
                r2 = dot(dx, dy, dz, dx, dy, dz, dim)
                hij = 0.5 * (hi + h[j])
                rs = SUPPORT * hij
                if r2 >= rs * rs:
                    continue
                count += 1
                buf[j, NN] += 1.0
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
                dvx, dvy, dvz = difference(vxi, vyi, vzi, v, j, dim)
                vdotx = dot(dvx, dvy, dvz, dx, dy, dz, dim)
                rhoj = rho[j]
                mj = m[j]
                ki = kj = 1.0  # axisymmetry: the pair's radius over each ring's own
                if rings is not None:
                    cij = 0.5 * (pradi + rings[j, 0])
                    ki = cij * iri
                    kj = cij * rings[j, 1]
                pij = 0.0
                side_i = side_j = 0.0  # each one's share of pij (axisymmetry: hoop_sums)
                if vdotx < 0.0:
                    mu = hij * vdotx / (r2 + eps * hij * hij)
                    cbar = 0.5 * (ci + c[j])
                    visc = -alpha * cbar * mu + beta * mu * mu
                    if hoop_sums is None:
                        pij = visc / (0.5 * (rhoi + rhoj))
                    else:
                        side_i = 0.5 * visc / rhoi * kj
                        side_j = 0.5 * visc / rhoj * ki
                        pij = side_i + side_j
                    if -mu > mmax:
                        mmax = -mu
                    if -mu > buf[j, MU]:
                        buf[j, MU] = -mu
                w = 1.0  # the stress term's weight
                wk = 1.0  # the other terms' (w held in [0, 1] when stress_only)
                if group is not None or damage is not None:
                    gj, cross, failed = pair_kind(group, damage, i, j, gi)
                    if cross or failed:
                        tense = in_tension(criterion, i, j, dx / r, dy / r, dz / r, vdotx,
                                           sig, rho, p, dim)
                        w = pair_weight(tense, gi, gj, weights, objects, failed)
                        wk = clipped(w) if stress_only else w
                        if cross:
                            si, sj = ST + NSTATS * gj, ST + NSTATS * gi
                            buf[i, si + CROSS] += 1.0
                            buf[j, sj + CROSS] += 1.0
                            if tense:
                                buf[i, si + TENSION] += 1.0
                                buf[j, sj + TENSION] += 1.0
                            if w == 0.0:
                                buf[i, si + CUT] += 1.0
                                buf[j, sj + CUT] += 1.0
                            elif w != 1.0:
                                buf[i, si + PARTIAL] += 1.0
                                buf[j, sj + PARTIAL] += 1.0
                ksi = ksj = 1.0  # axisymmetry: the stress terms' weights, see ``rings``
                if hoop_sums is not None:
                    ksi = rhoi / rhoj * ki
                    ksj = rhoj / rhoi * kj
                if sig is not None:
                    sxxj, sxyj, sxzj, syyj, syzj, szzj = symmetric(sig, j, dim)
                    if hoop_sums is not None:
                        sxx = sxxi * ksi + sxxj * ksj
                        sxy = sxyi * ksi + sxyj * ksj
                        syy = syyi * ksi + syyj * ksj
                    else:
                        sxx = sxxi + sxxj
                        sxy = sxyi + sxyj
                        syy = syyi + syyj
                    sxz = sxzi + sxzj
                    syz = syzi + syzj
                    szz = szzi + szzj
                else:
                    sxxj = -p[j] / (rhoj * rhoj)
                    sxyj = sxzj = syzj = 0.0
                    syyj = szzj = sxxj
                    sxx = sxxi * ksi + sxxj * ksj
                    sxy = sxz = syz = 0.0
                    syy = szz = sxx
                # the pair's stress, weighted: w sigma-terms + wk artificial stress
                sxx *= w
                sxy *= w
                syy *= w
                if three_d:
                    sxz *= w
                    syz *= w
                    szz *= w
                # the pair's velocity-gradient products dv^a g^b, each computed once for
                # the works (and the artificial stress's) and for both kinematics
                pxx = dvx * gx
                pxy = dvx * gy
                pyx = dvy * gx
                pyy = dvy * gy
                if three_d:
                    pxz = dvx * gz
                    pyz = dvy * gz
                    pzx = dvz * gx
                    pzy = dvz * gy
                    pzz = dvz * gz
                qxy = pxy + pyx
                if three_d:
                    qxz = pxz + pzx
                    qyz = pyz + pzy
                work_r = 0.0
                if R is not None:
                    f = kernel_wq(kernel, q, 1.0, dim) * iw_dp  # W_ij / W(dp), of q
                    fn = (f * f) * (f * f) if an == 4.0 else f ** an  # pow is slow
                    rxxj, rxyj, rxzj, ryyj, ryzj, rzzj = symmetric(R, j, dim)
                    rxx = fn * (rxxi + rxxj)
                    rxy = fn * (rxyi + rxyj)
                    ryy = fn * (ryyi + ryyj)
                    work_r = rxx * pxx + rxy * qxy + ryy * pyy
                    sxx += wk * rxx
                    sxy += wk * rxy
                    syy += wk * ryy
                    if three_d:
                        rxz = fn * (rxzi + rxzj)
                        ryz = fn * (ryzi + ryzj)
                        rzz = fn * (rzzi + rzzj)
                        work_r += rxz * qxz + ryz * qyz + rzz * pzz
                        sxz += wk * rxz
                        syz += wk * ryz
                        szz += wk * rzz
                pk = wk * pij
                # the force on i per unit m_j, and on j per unit m_i reversed
                fx = (sxx - pk) * gx + sxy * gy
                fy = sxy * gx + (syy - pk) * gy
                if three_d:
                    fx += sxz * gz
                    fy += syz * gz
                    fz = sxz * gx + syz * gy + (szz - pk) * gz
                    az += mj * fz
                    buf[j, A + 2] -= mi * fz
                ax += mj * fx
                buf[j, A] -= mi * fx
                if two_d:
                    ay += mj * fy
                    buf[j, A + 1] -= mi * fy
                vg = pxx + pyy
                if three_d:
                    vg += pzz
                # the work: each one's stress on the pair's strain, and its share of
                # the viscous and artificial-stress work
                if sig is not None:
                    ti = sxxi * pxx + sxyi * qxy + syyi * pyy
                    tj = sxxj * pxx + sxyj * qxy + syyj * pyy
                    if three_d:
                        ti += sxzi * qxz + syzi * qyz + szzi * pzz
                        tj += sxzj * qxz + syzj * qyz + szzj * pzz
                else:
                    ti = sxxi * vg
                    tj = sxxj * vg
                shared = 0.5 * wk * (pij * vg - work_r)
                dei += mj * (shared - w * ksi * ti)
                buf[j, E] += mi * (shared - w * ksj * tj)
                wj = mj * wk / rhoj * ki  # the areas (volumes) of the kinematics
                wi = areai * wk * kj
                if tensor:
                    gxx -= wj * pxx
                    buf[j, G] -= wi * pxx
                    if two_d:
                        gxy -= wj * pxy
                        gyx -= wj * pyx
                        gyy -= wj * pyy
                        buf[j, G + 1] -= wi * pxy
                        buf[j, G + dim] -= wi * pyx
                        buf[j, G + dim + 1] -= wi * pyy
                    if three_d:
                        gxz -= wj * pxz
                        gyz -= wj * pyz
                        gzx -= wj * pzx
                        gzy -= wj * pzy
                        gzz -= wj * pzz
                        buf[j, G + 2] -= wi * pxz
                        buf[j, G + 5] -= wi * pyz
                        buf[j, G + 6] -= wi * pzx
                        buf[j, G + 7] -= wi * pzy
                        buf[j, G + 8] -= wi * pzz
                else:  # a fluid needs only the divergence
                    gxx -= wj * vg
                    buf[j, G] -= wi * vg
                if hoop_sums is not None:
                    er += 2.0 * mj / rhoj * (ki - 1.0) * gx
                    eq += mj * wk * side_i * gx
                    buf[j, HS] -= 2.0 * areai * (kj - 1.0) * gx
                    buf[j, HS + 1] -= mi * wk * side_j * gx
        buf[i, A] += ax
        if two_d:
            buf[i, A + 1] += ay
        if three_d:
            buf[i, A + 2] += az
        buf[i, E] += dei
        buf[i, G] += gxx
        if tensor and two_d:
            buf[i, G + 1] += gxy
            buf[i, G + dim] += gyx
            buf[i, G + dim + 1] += gyy
        if tensor and three_d:
            buf[i, G + 2] += gxz
            buf[i, G + 5] += gyz
            buf[i, G + 6] += gzx
            buf[i, G + 7] += gzy
            buf[i, G + 8] += gzz
        if hoop_sums is not None:
            buf[i, HS] += er
            buf[i, HS + 1] += eq
        buf[i, NN] += count
        if mmax > buf[i, MU]:
            buf[i, MU] = mmax


@njit(cache=True)
def _sum_chunks(i, nc, sig, group, continuity, rho, acc, order, dv, drho, de, grad,
                hoop_sums, nn, mumax, stats):
    """Particle i's rows of ``acc`` summed over the chunks in chunk order, into its rates
    (row ``order[i]``)."""
    n = acc.shape[1]
    nchunks = acc.shape[0]
    dim = len(nc)
    tensor = sig is not None or grad is not None
    ngroups = stats.shape[1] if group is not None else 0
    A, E, G, HS, NN, MU, ST, width = columns(dim, tensor, hoop_sums is not None, ngroups)
    o = order[i]
    wrote = writers(i, nchunks, n)  # the chunks that can have written row i
    for k in range(dim):
        total = 0.0
        for t in range(wrote):
            total += acc[t, i, A + k]
        dv[o, k] = total
    total = 0.0
    for t in range(wrote):
        total += acc[t, i, E]
    de[o] = total
    div = 0.0
    for a in range(dim if tensor else 1):
        for b in range(dim if tensor else 1):
            total = 0.0
            for t in range(wrote):
                total += acc[t, i, G + a * dim + b]
            if grad is not None:
                grad[o, a, b] = total
            if a == b:
                div += total
    if continuity:
        drho[o] = -rho[i] * div
    if hoop_sums is not None:
        for k in range(2):
            total = 0.0
            for t in range(wrote):
                total += acc[t, i, HS + k]
            hoop_sums[o, k] = total
    total = 0.0
    largest = 0.0
    for t in range(wrote):
        total += acc[t, i, NN]
        largest = max(largest, acc[t, i, MU])
    nn[o] = int(total)
    mumax[o] = largest
    if group is not None:
        for b in range(ngroups):
            for k in range(NSTATS):
                total = 0.0
                for t in range(wrote):
                    total += acc[t, i, ST + NSTATS * b + k]
                stats[o, b, k] = int(total)


@njit(cache=True, parallel=True)
def kernel_sum(x, v, m, h, rho, p, sig, group, damage, kernel, lo, size, nc, start, order,
               hnear, coupling, acc, rho_sum, nn):
    """``rho_sum_i = sum_j w_ij m_j W_ij`` (self term included; density method ``sum_mW``)
    and the neighbour count ``nn_i`` (``j != i`` within the pair support ``2 h_ij``),
    each pair computed once as in ``pair_rates``, whose ``acc`` it takes (its first two
    columns). The inputs are in the particles' own order, read through ``order``.
    ``sig``, ``group``, ``damage`` and ``coupling`` are as in ``pair_rates``.

    The tension test of ``w_ij`` reads ``rho``, ``p`` and ``sig`` of the last evaluation
    (the density must be known before the pressure), so ``rho_sum`` must be another array.
    """
    for t in prange(acc.shape[0]):  # t as int64, as in pair_rates
        _kernel_sum_chunk(np.int64(t), x, v, m, h, rho, p, sig, group, damage, kernel, lo, size,
                          nc, start, order, hnear, coupling, acc)
    for a in prange(x.shape[0]):
        _kernel_sum_total(np.int64(a), acc, order, rho_sum, nn)


@njit(cache=True, fastmath={"contract"})
def _kernel_sum_chunk(t, x, v, m, h, rho, p, sig, group, damage, kernel, lo, size, nc, start,
                      order, hnear, coupling, acc):
    """Chunk t of ``kernel_sum``, into ``acc[t]`` (a function of its own, as
    ``_pair_chunk``)."""
    n = x.shape[0]
    dim = len(nc)  # compile-time, as in pair_rates
    weights, objects, criterion = coupling.weights, coupling.objects, coupling.criterion
    nchunks = acc.shape[0]
    begin, end_a = chunk(t, nchunks, n)
    buf = acc[t]
    for a in range(begin, n):
        buf[a, 0] = 0.0
        buf[a, 1] = 0.0
    for a in range(begin, end_a):
        i = np.uint64(order[a])  # unsigned: no wraparound on the loads (pair_rates)
        gi = group[i] if group is not None else -1
        xi, yi, zi = vector(x, i, dim)
        hi = h[i]
        mi = m[i]
        total = mi * kernel_w(kernel, 0.0, hi, dim)
        count = 0
        reach = search_radius(xi, yi, zi, hi, lo, size, nc, hnear)
        block = rows_around(yi, zi, reach, lo, size, nc)
        for row in range(block[2]):
            first, end = row_range(row, block, xi, yi, zi, reach, lo, size, nc, start)
            for k in range(max(first, a + 1), end):
                j = np.uint64(order[k])
                dx, dy, dz = difference(xi, yi, zi, x, j, dim)
                r2 = dot(dx, dy, dz, dx, dy, dz, dim)
                hij = 0.5 * (hi + h[j])
                rs = SUPPORT * hij
                if r2 < rs * rs:
                    r = np.sqrt(r2)
                    w = 1.0
                    if (group is not None or damage is not None) and r > 0.0:
                        gj, cross, failed = pair_kind(group, damage, i, j, gi)
                        if cross or failed:
                            vxi, vyi, vzi = vector(v, i, dim)
                            dvx, dvy, dvz = difference(vxi, vyi, vzi, v, j, dim)
                            vdotx = dot(dvx, dvy, dvz, dx, dy, dz, dim)
                            tense = in_tension(criterion, i, j, dx / r, dy / r, dz / r,
                                               vdotx, sig, rho, p, dim)
                            w = pair_weight(tense, gi, gj, weights, objects, failed)
                            if coupling.stress_only:
                                w = clipped(w)
                    wkern = w * kernel_w(kernel, r, hij, dim)
                    total += m[j] * wkern
                    buf[k, 0] += mi * wkern
                    count += 1
                    buf[k, 1] += 1.0
        buf[a, 0] += total
        buf[a, 1] += count


@njit(cache=True)
def _kernel_sum_total(a, acc, order, rho_sum, nn):
    """The a-th particle's (cell order) rows of ``acc`` summed over the chunks in chunk
    order."""
    n = acc.shape[1]
    nchunks = acc.shape[0]
    total = 0.0
    count = 0.0
    for t in range(writers(a, nchunks, n)):
        total += acc[t, a, 0]
        count += acc[t, a, 1]
    i = order[a]
    rho_sum[i] = total
    nn[i] = int(count)
