"""Tests of the cell-list neighbour search against an O(N^2) brute force count.

A pair (i, j != i) are neighbours when |x_ij| < SUPPORT * (h_i + h_j) / 2, the same
strict inequality the solver uses; the brute force evaluates it with the same floating
point operations so that the counts must agree exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

from solver.forces import kernel_sum
from solver.kernels import CUBIC_SPLINE
from solver.kernels import SUPPORT
from solver.neighbours import MAX_CELLS_PER_PARTICLE, build_cells


def brute_force(x, h):
    n, dim = x.shape
    counts = np.zeros(n, dtype=np.int64)
    for i in range(n):
        dx = x[i, 0] - x[:, 0]
        r2 = dx * dx
        if dim > 1:
            dy = x[i, 1] - x[:, 1]
            r2 = dx * dx + dy * dy
        rs = SUPPORT * 0.5 * (h[i] + h)
        inside = r2 < rs * rs
        inside[i] = False
        counts[i] = inside.sum()
    return counts


def cell_counts(x, h):
    x = np.ascontiguousarray(x, dtype=np.float64)
    cells = build_cells(x, SUPPORT * h.max())
    nn = np.full(len(x), -1, dtype=np.int64)
    n = len(x)
    links = (np.zeros(0, np.int64), np.zeros((1, 1)), np.zeros(0), False, False, 0)
    kernel_sum(x, np.zeros_like(x), np.ones(n), h, np.ones(n), np.zeros(n),
               np.zeros((0, x.shape[1], x.shape[1])), False, CUBIC_SPLINE, *cells, links,
               np.empty(n), nn)
    return nn, cells


def _check_cells(x, cells, support):
    lo, size, ncx, ncy, start, order = cells
    n = len(x)
    assert size >= support
    assert ncx * ncy <= MAX_CELLS_PER_PARTICLE * n + 16
    assert start[0] == 0 and start[-1] == n and np.all(np.diff(start) >= 0)
    assert np.array_equal(np.sort(order), np.arange(n))  # every particle binned once


@pytest.mark.parametrize("dim", [1, 2])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_particles(dim, seed):
    rng = np.random.default_rng(seed)
    n = 400
    x = rng.uniform(-1.0, 2.0, size=(n, dim))
    h = rng.uniform(0.05, 0.2, n) if dim == 2 else rng.uniform(0.004, 0.03, n)
    nn, cells = cell_counts(x, h)
    _check_cells(x, cells, SUPPORT * h.max())
    expected = brute_force(x, h)
    assert np.array_equal(nn, expected)
    assert expected.max() > 3  # the sets are dense enough to test something


@pytest.mark.parametrize("dim", [1, 2])
def test_far_particles_force_the_cell_cap(dim):
    rng = np.random.default_rng(42 + dim)
    n = 300
    x = rng.uniform(0.0, 1.0, size=(n, dim))
    h = rng.uniform(0.02, 0.08, n) if dim == 2 else rng.uniform(0.002, 0.01, n)
    # a few particles flung far away, one with a close companion
    x[0] = 1.0e5
    x[1] = -3.0e4
    x[2] = x[0] + 0.25 * SUPPORT * h[2]
    x[3, 0] = 7.0e3
    nn, cells = cell_counts(x, h)
    support = SUPPORT * h.max()
    _check_cells(x, cells, support)
    assert cells[1] > 100 * support  # the cap made the cells grow
    expected = brute_force(x, h)
    assert np.array_equal(nn, expected)
    assert expected[0] == expected[2] == 1
    assert expected[1] == 0
    assert expected.max() > 3


def test_lattice_with_neighbours_exactly_at_the_support_edge():
    """Lattice neighbours at exactly 2h are not neighbours (strict inequality)."""
    dx = 0.5
    k = np.arange(12)
    X, Y = np.meshgrid(k * dx, k * dx, indexing="ij")
    x = np.column_stack([X.ravel(), Y.ravel()])
    for h_over_dx in (0.5, 1.0, 1.5, 1.2):
        h = np.full(len(x), h_over_dx * dx)
        nn, _ = cell_counts(x, h)
        expected = brute_force(x, h)
        assert np.array_equal(nn, expected)
    # h = dx: 2h = 2 dx exactly, so an interior site has the 8 sites of its 3x3 block;
    # the sites at (2, 0) dx lie exactly on the support edge and are excluded
    nn, _ = cell_counts(x, np.full(len(x), dx))
    interior = (X.ravel() > 2 * dx) & (X.ravel() < 9 * dx) & (Y.ravel() > 2 * dx) & (Y.ravel() < 9 * dx)
    assert np.all(nn[interior] == 8)


def test_coincident_and_single_particles():
    x = np.zeros((5, 2))
    h = np.full(5, 0.1)
    nn, cells = cell_counts(x, h)
    assert cells[2] == 1 and cells[3] == 1
    assert np.all(nn == 4)
    nn, _ = cell_counts(np.array([[3.0, -1.0]]), np.array([0.2]))
    assert nn[0] == 0
    x1 = np.array([[0.0], [0.0], [1.0]])
    nn, _ = cell_counts(x1, np.full(3, 0.1))
    assert np.array_equal(nn, [1, 1, 0])


def test_very_far_particle_in_both_directions():
    rng = np.random.default_rng(5)
    x = rng.uniform(0.0, 1.0, size=(50, 2))
    h = np.full(50, 0.15)
    x[5] = 1.0e9
    nn, cells = cell_counts(x, h)
    _check_cells(x, cells, SUPPORT * h.max())
    assert np.array_equal(nn, brute_force(x, h))


def test_astronomically_far_particle_does_not_crash_the_interpreter():
    """Run in a child process (inf and NaN crash the same way; one child keeps this fast)."""
    import subprocess
    import sys

    code = (
        "import numpy as np\n"
        "from solver.neighbours import build_cells\n"
        "x = np.random.default_rng(0).uniform(0, 1, (50, 2))\n"
        "x[0, 0] = 1e30\n"
        "try:\n"
        "    build_cells(x, 0.1)\n"
        "except Exception:\n"
        "    pass\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=120)
    assert proc.returncode == 0, proc.returncode


def test_cell_ordered_pair_pass_is_bit_identical_to_the_direct_one():
    """The pair loop on cell-ordered copies (solver/ordering.py) gives the same rates, to
    the last bit, as on the particles in their own order: every particle sees its
    neighbours in the same sequence."""
    import sphstudy
    from pathlib import Path

    from solver import forces
    from solver.simulation import Simulation
    from sphstudy.scene import build_scene

    seed = Path(__file__).resolve().parents[1] / "studies" / "seed_scene.yaml"
    data = sphstudy.load_spec(seed).model_dump(by_alias=True)
    data["particles"] = {"nparticles": 800}
    data["coupling"] = {"mode": "partial", "factor": 0.5}
    scene = build_scene(sphstudy.parse_spec(data))
    sim = Simulation(scene.state, scene.table, scene.numerics, scene.factors)
    sim.initialise()
    for _ in range(40):  # let the plate move and the lattice deform
        sim.step()
    s, num = sim.state, sim.num
    sim._pair_pass(sim.cells)  # both passes on the same inputs: the state as it is now
    direct = {k: np.zeros_like(getattr(s, k)) for k in ("dv", "drho", "de", "grad", "nn",
                                                         "mumax", "stats")}
    forces.pair_rates(s.x, s.v, s.m, s.rho, s.h, s.p, sim._c, sim._sig, s.strength, True,
                      num.kernel, num.alpha, num.beta, num.eps, *sim.cells, sim.links,
                      sim.astress, *direct.values())
    for name, values in direct.items():
        assert np.array_equal(values, getattr(s, name)), name
    assert not np.array_equal(sim.cells[-1], np.arange(len(s.m)))  # the order is not trivial
