# Scenario S1 of Section IV: parametric uncertainties only (conditions of Theorem 1 b).
/**/arc_sim:
  ros__parameters:
    scenario: s1
    w_e: 0.0
    disturbance_amplitude: 0.0
