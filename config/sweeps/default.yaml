# The default robustness sweep (make sweep): 100 Latin-hypercube points over surfaces,
# sensing and model mismatch, each run by the six laws (600 cases, 4 s of S1 each): the
# five tuned ones (config/tuned/) and ARC with the paper's gains (arc_paper).
# Axis names are `arc-force-control simulate --set` parameters (plus beta_scale and a
# scalar force_bias); see arc_force_control/analysis/sweep.py.
name: default
scenario: s1
duration: 4.0
controllers: [arc, arc_paper, drc, ac, hybrid, admittance]
design: lhs
cases: 100
seed: 2026
heatmap: [k_e, force_delay_samples]   # the report's two most telling axes
axes:
  k_e: {range: [500.0, 50000.0], scale: log}     # [N/m] surface stiffness
  mu: {range: [0.0, 0.6]}                        # surface friction
  w_e: {range: [0.0, 18.85]}                     # [rad/s] surface motion (S2: 6 pi)
  phi_e_amplitude: {range: [0.0, 0.005]}         # [m] its amplitude
  disturbance_amplitude: {range: [0.0, 40.0]}    # [N] (S2: 30; ARC assumes <= 45)
  force_noise: {range: [0.0, 3.0]}               # [N] white noise per component
  force_bias: {range: [-3.0, 3.0]}               # [N] the same on x and y
  force_delay_samples: {range: [0, 3], integer: true}
  command_delay_samples: {range: [0, 1], integer: true}   # topic -> effort interface
  beta_scale: {range: [0.7, 1.5]}                # payload mismatch: true beta x this
  seed: {range: [0, 1000000], integer: true}     # of the sensor noise
