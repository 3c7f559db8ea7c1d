# Scenario a1: Section IV's S1 on an arm, parametric uncertainty only. An unknown 2 kg
# payload (its centre off the tool axis), an unknown table stiffness inside the law's set,
# friction; the tool slides a 5 cm circle at 5 cm/s while tracking a moving normal force.
/**/arc_sim:
  ros__parameters:
    scenario: a1
    k_e: 2000.0                 # [N/m] (the law starts from 500)
    mu: 0.2
    rest_amplitude: 0.0         # [m] the table does not move
    rest_frequency: 0.0
    payload_mass: 2.0           # [kg]
    payload_com: [0.01, -0.02, -0.05]                  # [m] tool frame
    payload_inertia: [0.004, 0.0, 0.004, 0.0, 0.0, 0.002]  # [kg m^2] about its centre
    disturbance_amplitude: 0.0
