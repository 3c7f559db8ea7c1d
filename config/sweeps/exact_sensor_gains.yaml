# The default sweep's points run by the two baselines with the gains they had before every
# law was tuned over the sensing profile (a grid search on the exact nominal S1 case): what
# tuning under delay changed (make docs; docs/sweep_exact_gains.md). Everything but the
# name, the controllers and the fixed gains is the default spec's, so the points are its.
name: exact_sensor_gains
scenario: s1
duration: 4.0
controllers: [hybrid, admittance]
fixed:   # the earlier exact-sensor choice (motion loop omega = 500 rad/s)
  motion_kp: 250000.0
  motion_kd: 1000.0
  hybrid_force_kp: 40.0
  hybrid_force_ki: 3200.0
  hybrid_normal_damping: 800.0
  admittance_kp: 250000.0  # the same 500 rad/s PD loop under the admittance
  admittance_kd: 1000.0
  admittance_mass: 1.0
  admittance_damping: 5.0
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
