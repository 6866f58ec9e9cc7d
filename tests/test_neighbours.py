"""Tests of the cell-list neighbour search against an O(N^2) brute force count.

A pair (i, j != i) are neighbours when |x_ij| < SUPPORT * (h_i + h_j) / 2, the same
strict inequality the solver uses; the brute force evaluates it with the same floating
point operations, but for the solver's fused multiply-adds (``fastmath={"contract"}``),
which round the same here: the lattices' distances are exact in binary, and the random
sets have no pair at the support's edge. So the counts must agree exactly.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

from solver.coupling import NO_COUPLING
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
        if dim > 2:
            dz = x[i, 2] - x[:, 2]
            r2 = dx * dx + dy * dy + dz * dz
        rs = SUPPORT * 0.5 * (h[i] + h)
        inside = r2 < rs * rs
        inside[i] = False
        counts[i] = inside.sum()
    return counts


def cell_counts(x, h):
    x = np.ascontiguousarray(x, dtype=np.float64)
    cells = build_cells(x, h)
    nn = np.full(len(x), -1, dtype=np.int64)
    n = len(x)
    kernel_sum(x, np.zeros_like(x), np.ones(n), h, np.ones(n), np.zeros(n), None, None, None,
               CUBIC_SPLINE, *cells, NO_COUPLING, np.empty((numba.get_num_threads(), n, 2)),
               np.empty(n), nn)
    return nn, cells


def _check_cells(x, cells, h):
    lo, size, nc, start, order, hnear = cells
    n = len(x)
    assert size >= h.max()  # cells of side h_max or larger
    assert hnear.max() == h.max() and np.all(hnear >= 0.0)
    assert len(nc) == x.shape[1]  # one count per axis: the dimension, known when compiling
    assert np.prod(nc) <= MAX_CELLS_PER_PARTICLE * n + 16
    assert start[0] == 0 and start[-1] == n and np.all(np.diff(start) >= 0)
    assert np.array_equal(np.sort(order), np.arange(n))  # every particle binned once


#: Smoothing lengths of random sets on [-1, 2]^dim dense enough to have neighbours.
H_RANGE = {1: (0.004, 0.03), 2: (0.05, 0.2), 3: (0.15, 0.45)}


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_particles(dim, seed):
    rng = np.random.default_rng(seed)
    n = 400
    x = rng.uniform(-1.0, 2.0, size=(n, dim))
    h = rng.uniform(*H_RANGE[dim], n)
    nn, cells = cell_counts(x, h)
    _check_cells(x, cells, h)
    expected = brute_force(x, h)
    assert np.array_equal(nn, expected)
    assert expected.max() > 3  # the sets are dense enough to test something


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_far_particles_force_the_cell_cap(dim):
    rng = np.random.default_rng(42 + dim)
    n = 300
    x = rng.uniform(0.0, 1.0, size=(n, dim))
    h = {1: rng.uniform(0.002, 0.01, n), 2: rng.uniform(0.02, 0.08, n),
         3: rng.uniform(0.08, 0.2, n)}[dim]
    # a few particles flung far away, one with a close companion
    x[0] = 1.0e5
    x[1] = -3.0e4
    x[2] = x[0] + 0.25 * SUPPORT * h[2]
    x[3, 0] = 7.0e3
    nn, cells = cell_counts(x, h)
    _check_cells(x, cells, h)
    assert cells[1] > 100 * h.max()  # the cap made the cells grow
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
    assert cells[2] == (1, 1)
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
    _check_cells(x, cells, h)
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
        "    build_cells(x, np.full(50, 0.05))\n"
        "except Exception:\n"
        "    pass\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=120)
    assert proc.returncode == 0, proc.returncode


def test_rates_do_not_depend_on_how_the_particles_are_numbered():
    """The pair pass (cells, cell-ordered copies, the loop writing back by index) gives every
    particle the same rates whatever its index: the seed scene with two groups, a partial
    disconnect and disturbed velocities and densities (so that every term and the tension
    test act), evaluated as built and with its particles shuffled. Equal to round-off
    (a shuffle changes the order in which a cell's particles are summed); the neighbour
    and group pair counts exactly."""
    import sphstudy
    from pathlib import Path

    from solver.simulation import Simulation, State
    from sphstudy.runner.scene import build_scene

    seed = Path(__file__).resolve().parents[1] / "studies" / "seed_scene.yaml"
    data = sphstudy.load_spec(seed).model_dump(by_alias=True)
    data["particles"] = {"nparticles": 800}
    data["coupling"] = {"mode": "partial", "factor": 0.5}
    scene = build_scene(sphstudy.parse_spec(data))
    s = scene.state
    n = len(s.m)
    rng = np.random.default_rng(7)
    s.v += rng.normal(scale=0.05 * np.abs(s.v).max(), size=s.v.shape)  # compression, tension
    s.rho *= 1.0 + 0.02 * rng.standard_normal(n)
    perm = rng.permutation(n)
    shuffled = State.from_dict({k: (v[perm] if isinstance(v, np.ndarray) and v.shape[:1] == (n,)
                                    else v) for k, v in s.to_dict().items()})
    rates = ("dv", "drho", "de", "grad", "mumax")
    out = []
    for state in (s, shuffled):
        sim = Simulation(state, scene.table, scene.numerics, scene.coupling)
        sim.evaluate()
        out.append(sim.state)
    inverse = np.argsort(perm)
    for name in rates:
        a, b = getattr(out[0], name), getattr(out[1], name)[inverse]
        assert np.abs(a).max() > 0.0, name
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * np.abs(a).max(), err_msg=name)
    for name in ("nn", "stats"):
        assert np.array_equal(getattr(out[1], name)[inverse], getattr(out[0], name)), name
    assert out[0].stats[..., 1].sum() > 0  # cross-group pairs in tension were tested
