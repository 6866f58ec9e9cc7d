"""This machine's limits, measured by small numba probes, for ``bench.py``'s physical-limit line.

- ``bandwidth``: memory bandwidth, a STREAM triad ``a = b + s c`` over three arrays of
  2**24 doubles (128 MiB each, far beyond any cache), counted as 24 bytes per element
  (the write-allocate read of ``a`` not counted, as STREAM does); one thread and all.
- ``scalar``: peak scalar floating-point rate, sixteen independent chains of
  ``x = x * a + b`` (a fused multiply-add each, two flops) that LLVM keeps in scalar
  registers (numba does no SLP vectorisation); one thread.
- ``simd``: peak vector rate, the same recurrence applied eight times to every element
  of an array that fits in L1, a loop LLVM vectorises; one thread.

Each is the best of five timings. ``python benchmarks/limits.py`` prints them as JSON:
``bench.py`` runs it in a process of its own, since its 384 MiB of arrays would
otherwise stay in the peak memory its workers inherit. The pair pass's fraction of each
is its measured rate over the limit: flops per pair counted from the code
(``PAIR_FLOPS``) times pairs per second, and the bytes per pair it loads and stores
(``PAIR_BYTES``) times pairs per second, over the bandwidth (an upper bound of the DRAM
share: most of those bytes come from cache, since neighbours are adjacent in cell order).
"""

from __future__ import annotations

import time

import numba
import numpy as np
from numba import njit, prange

#: Floating-point operations of one pair of the 2D seed scene's pair pass (strength, two
#: groups, continuity, no artificial stress; a pair within the support, neither cut nor
#: across groups), counted from ``solver/forces.py`` operation by operation: distance
#: and support test 9, sqrt and 1/h 2, q 1, the cubic spline's dW/dr over r 9, the
#: gradient 2, dv and v.x 5, the viscosity 15 (approaching pairs; 0 otherwise: 7.5 on
#: average), the stress sum and its weight 6, the pressure weight 1, the force 8 and its
#: two accumulations 8, the products dv^a g^b 4 and v.grad 1, both work contractions 11,
#: the shared viscous work 4, both energy accumulations 8, the two areas 3, both velocity
#: gradients 16. Divisions (4, of them 2 in the viscosity) and the square root count one
#: each.
PAIR_FLOPS = 105.5
#: Bytes one such pair loads and stores: j's position (2), velocity (2), h, rho, sound
#: speed, mass, sigma/rho^2 (3) and group (10 doubles, 80 bytes), and the read and write
#: of j's accumulator row (momentum 2, energy 1, gradient 4, count 1, |mu| 1 on
#: approaching pairs: 8.5 doubles each way, 136 bytes).
PAIR_BYTES = 216.0

#: The same for a pair of the 3D seed scene, term by term as above: distance and test 12,
#: sqrt and 1/h 2, q 1, dW/dr 9, the gradient 3, dv and v.x 8, the viscosity 7.5, the
#: stress sum and its weight 12, the pressure weight 1, the force 18 and its accumulations
#: 12, the products 9 and v.grad 2, both work contractions 25, the shared viscous work 4,
#: the energy accumulations 8, the areas 3, both velocity gradients 36: 1.64 times the 2D
#: count.
PAIR_FLOPS_3D = 172.5
#: Its bytes: j's position, velocity (3 each), h, rho, sound speed, mass, sigma/rho^2 (6)
#: and group (16 doubles, 128 bytes), and its accumulator row each way (momentum 3, energy
#: 1, gradient 9, count 1, |mu| on approaching pairs: 14.5 doubles, 232 bytes).
PAIR_BYTES_3D = 360.0

#: The same for the gather form (before each pair was computed once), per pair as seen
#: from one side (each pair twice): distance and test 9, sqrt and 1/h 2, q 1, dW/dr 9,
#: gradient 2, dv and v.x 5, viscosity 7.5, stress sum 3, force 10, accumulation 2,
#: v.grad 3, viscous work 3, the area 1, the work and gradient accumulators 24.
GATHER_FLOPS = 81.5
#: Its loads per such pair: j's data as above, no accumulator.
GATHER_BYTES = 80.0

N_STREAM = 2**24
N_SIMD = 512
CHAINS_REPEATS = 2_000_000


@njit(cache=True, parallel=True)
def _triad(a, b, c, s):
    for i in prange(a.shape[0]):
        a[i] = b[i] + s * c[i]


@njit(cache=True, fastmath={"contract"})
def _scalar(n, a, b):
    x0 = x1 = x2 = x3 = x4 = x5 = x6 = x7 = 1.0
    y0 = y1 = y2 = y3 = y4 = y5 = y6 = y7 = 2.0
    for _ in range(n):
        x0 = x0 * a + b
        x1 = x1 * a + b
        x2 = x2 * a + b
        x3 = x3 * a + b
        x4 = x4 * a + b
        x5 = x5 * a + b
        x6 = x6 * a + b
        x7 = x7 * a + b
        y0 = y0 * a + b
        y1 = y1 * a + b
        y2 = y2 * a + b
        y3 = y3 * a + b
        y4 = y4 * a + b
        y5 = y5 * a + b
        y6 = y6 * a + b
        y7 = y7 * a + b
    return x0 + x1 + x2 + x3 + x4 + x5 + x6 + x7 + y0 + y1 + y2 + y3 + y4 + y5 + y6 + y7


@njit(cache=True, fastmath={"contract"})
def _simd(y, repeats, a, b):
    for _ in range(repeats):
        for k in range(y.shape[0]):
            v = y[k]
            v = v * a + b
            v = v * a + b
            v = v * a + b
            v = v * a + b
            v = v * a + b
            v = v * a + b
            v = v * a + b
            v = v * a + b
            y[k] = v


def _best(fn, repeats=5):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def _bandwidth(threads: int) -> float:
    a, b, c = (np.full(N_STREAM, 1.0) for _ in range(3))
    numba.set_num_threads(threads)
    _triad(a, b, c, 0.5)  # compiled and the pages touched before the clock
    return 24.0 * N_STREAM / _best(lambda: _triad(a, b, c, 0.5))


def measure() -> dict:
    """The limits: bytes/s (one thread and all), scalar and SIMD flops/s (one thread)."""
    threads = numba.get_num_threads()
    out = {"threads": threads}
    try:
        for count in sorted({1, threads}):
            out[f"bandwidth_{count}"] = _bandwidth(count)
    finally:
        numba.set_num_threads(threads)
    alpha, beta = 0.999999, 1e-9  # a fixed point near 1e-3: no overflow, no denormals
    _scalar(10, alpha, beta)
    out["scalar_flops"] = 32.0 * CHAINS_REPEATS / _best(lambda: _scalar(CHAINS_REPEATS, alpha, beta))
    y = np.full(N_SIMD, 1.0)
    repeats = CHAINS_REPEATS // 64
    _simd(y, 1, alpha, beta)
    out["simd_flops"] = 16.0 * N_SIMD * repeats / _best(lambda: _simd(y, repeats, alpha, beta))
    return out


def pair_fractions(limits: dict, pairs_per_s: float, threads: int, flops_per_pair: float,
                   bytes_per_pair: float) -> dict:
    """A pair pass computing ``pairs_per_s`` pairs a second on ``threads`` threads against
    the limits (peaks scaled by the threads; bandwidth as measured at that count)."""
    flops = flops_per_pair * pairs_per_s
    bandwidth = limits.get(f"bandwidth_{threads}", float("nan"))
    return {"gflops": flops / 1e9, "of_scalar_peak": flops / (threads * limits["scalar_flops"]),
            "of_simd_peak": flops / (threads * limits["simd_flops"]),
            "of_bandwidth": bytes_per_pair * pairs_per_s / bandwidth}


if __name__ == "__main__":
    import json

    print(json.dumps(measure()))
