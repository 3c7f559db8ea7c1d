# The sweep inside ARC's own assumptions (make sweep): 80 Latin-hypercube points where the
# plant lies in every set and bound the law is designed for (config/controller.yaml:
# k_e in [250, 5000] N/m, beta in its box, mu <= 0.4, |dPhi_e/dt| <= delta_e = 0.05 m/s,
# |f~| = sqrt(2) a <= 45 N), under the sensing a real arm has: force delay 0-2 samples,
# command delay 0-1, noise up to 2 N, bias up to 2 N. Each run by the six laws (480 cases).
# k_e starts at 1100 N/m: below about 1000 the pressed tool leaves the arm's reach.
name: inside
scenario: s1
duration: 4.0
controllers: [arc, arc_paper, drc, ac, hybrid, admittance]
design: lhs
cases: 80
seed: 2027
heatmap: [k_e, force_delay_samples]
axes:
  k_e: {range: [1100.0, 5000.0], scale: log}     # [N/m]
  mu: {range: [0.0, 0.4]}
  w_e: {range: [0.0, 18.85]}                     # [rad/s]
  phi_e_amplitude: {range: [0.0, 0.0026]}        # [m]: a w_e <= 0.049 m/s
  disturbance_amplitude: {range: [0.0, 31.0]}    # [N]: sqrt(2) a <= 43.8
  force_noise: {range: [0.0, 2.0]}               # [N]
  force_bias: {range: [-2.0, 2.0]}               # [N]
  force_delay_samples: {range: [0, 2], integer: true}
  command_delay_samples: {range: [0, 1], integer: true}
  beta_scale: {range: [0.7, 1.05]}               # inside beta_max / beta (1.066 for p2)
  seed: {range: [0, 1000000], integer: true}
