# A robustness sweep on the UR5e (make sweep-arm): 40 Latin-hypercube points over the
# surface, the payload and the sensing, each run by four laws (160 cases, 4 s of a1 each):
# ARC and DRC on the reference gains, the two baselines on their tuned ones. Axis names are
# `arc-force-control simulate --robot ur5e --set` parameters, plus the controller node's
# force_lowpass; see arc_force_control/analysis/sweep.py.
name: arm
robot: ur5e
scenario: a1
duration: 4.0
controllers: [arc, drc, hybrid, admittance]
design: lhs
cases: 40
seed: 2026
axes:
  k_e: {range: [500.0, 20000.0], scale: log}   # [N/m] surface stiffness (the law's set: 250-5000)
  mu: {range: [0.0, 0.5]}                      # surface friction (the law's set: 0-0.4)
  payload_mass: {range: [0.0, 5.0]}            # [kg] (the law's set: 0-4)
  force_noise: {range: [0.0, 2.0]}             # [N] white noise on each force component
  force_delay_samples: {range: [0, 2], integer: true}
  seed: {range: [0, 1000000], integer: true}   # of the sensor noise
