# Scenario a2: Section IV's S2 on an arm. As a1, and the table's rest position moves along
# its normal (2 mm at 1 Hz) while a task-space force switches direction every second.
/**/arc_sim:
  ros__parameters:
    scenario: a2
    k_e: 2000.0
    mu: 0.2
    rest_amplitude: 0.002       # [m]
    rest_frequency: 1.0         # [Hz]
    payload_mass: 2.0
    payload_com: [0.01, -0.02, -0.05]
    payload_inertia: [0.004, 0.0, 0.004, 0.0, 0.0, 0.002]
    disturbance_amplitude: 10.0 # [N]
    disturbance_period: 1.0     # [s]
