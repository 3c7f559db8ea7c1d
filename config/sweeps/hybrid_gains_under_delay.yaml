# Which of the hybrid law's tuned gains breaks it under a force sensor delay: its force PI
# over a small grid at one and two samples of delay (S1, 4 s), the motion loop as tuned.
#   arc-force-control sweep config/sweeps/hybrid_gains_under_delay.yaml --out runs/hybrid_delay
name: hybrid_gains_under_delay
scenario: s1
duration: 4.0
controllers: [hybrid]
design: grid
heatmap: [hybrid_force_ki, hybrid_force_kp]
axes:
  hybrid_force_kp: [2.0, 10.0, 40.0]
  hybrid_force_ki: [50.0, 400.0, 3200.0]
  force_delay_samples: [1, 2]
