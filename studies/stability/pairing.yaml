# yaml-language-server: $schema=../../schemas/run_spec.schema.json
# Pairing instability at 40 neighbours: a 2D plane-strain Al block, 2 x 2 cm, compressed
# to 3.5 g/cm^3 (about 27 GPa) and released, hydrodynamic, with h = 1.8 spacings (about
# 40 neighbours) and particles jittered by 0.2 spacings (a perfect lattice hides the
# instability). The cubic spline's gradient vanishes at r -> 0, so under pressure
# neighbours closer than its inflection point (q = 2/3) are weakly repelled and pair up;
# a Wendland kernel (positive Fourier transform) does not (Dehnen & Aly 2012). The
# viscosity is weak (alpha 0.1, beta 0.2): the default alpha 1 damps the pairing mode
# over this time. The stability study runs it with both kernels.
title: pairing instability at 40 neighbours, compressed Al block released
units: cgs
dimension: 2
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e+5, s: 1.40, gamma0: 1.97, solid_density: 2.703}
regions:
  block:
    shape: {type: box, lower: [-1.0, -1.0], upper: [1.0, 1.0]}
    density: 3.5
    eos: al
particles: {spacing: 0.02, jitter: 0.2}
smoothing: {h_inp: 1.8, h_vary: true}
kernel: cubic_spline
viscosity: {alpha: 0.1, beta: 0.2}
control: {max_time: 3.5e-6}
output:
  history: {interval: 1.0e-8}
