# Scenario S2 of Section IV: time-varying surface rest position and large disturbances.
/**/arc_sim:
  ros__parameters:
    scenario: s2
    w_e: 18.84955592153876    # [rad/s] 6 pi
    disturbance_amplitude: 30.0
