# yaml-language-server: $schema=../../schemas/run_spec.schema.json
# Pairing instability: a 2D plane-strain Al block struck at 2 km/s, hydrodynamic, with
# h = 1.8 spacings (about 40 neighbours) and particles jittered by 0.2 spacings off the
# lattice (a perfect lattice hides the instability). The cubic spline's gradient vanishes
# at r -> 0, so under compression neighbours closer than its inflection point (q = 2/3)
# are weakly repelled and may pair up; a Wendland kernel (positive Fourier transform)
# does not pair (Dehnen & Aly 2012). The stability study runs it with both kernels and
# records the closest pair and the clumped fraction of each.
title: pairing instability at 40 neighbours, Al block struck at 2 km/s
units: cgs
dimension: 2
materials:
  eos:
    al: {model: linear_us_up, c0: 5.24e+5, s: 1.40, gamma0: 1.97, solid_density: 2.703}
regions:
  flyer:
    shape: {type: box, lower: [-0.3, -0.3], upper: [0.0, 0.3]}
    density: 2.703
    velocity: [2.0e+5, 0.0]
    eos: al
  target:
    shape: {type: box, lower: [0.0, -0.3], upper: [0.6, 0.3]}
    density: 2.703
    eos: al
particles: {spacing: 0.01, jitter: 0.2}
smoothing: {h_inp: 1.8, h_vary: true}
kernel: cubic_spline
control: {max_time: 2.5e-6}
output:
  history: {interval: 1.0e-8}
