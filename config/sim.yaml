# The true SCARA-plus-surface plant of Section IV (node arc_sim). Scenario files in
# scenarios/ override the values that differ between S1 and S2.
/**/arc_sim:
  ros__parameters:
    scenario: s1
    beta: [5.1023, 0.7502, 1.03685]   # [kg m^2] true p1, p2, p3 (10 kg payload)
    k_e: 4000.0               # [N/m] surface stiffness
    mu: 0.3                   # surface friction coefficient, Eq. (70)
    phi_e_amplitude: 0.0025   # [m] Phi_e(t) = a cos(w_e t)
    w_e: 0.0                  # [rad/s]
    disturbance_amplitude: 0.0  # [N] f~ = (-1)^round(t) [a, a] in Eq. (4)
    disturbance_start: 0.0    # [s] the disturbance acts from this time on
    initial_r_p: 0.0          # [m]
    initial_f_n: -5.0         # [N] preload, negative = pushing on the surface
    initial_gap: 0.0          # [m] > 0: start this far off the surface instead
    sample_period: 0.002      # [s] torque held over each sample
    plant_step: 0.002         # [s] RK4 step (convergence: docs/performance.md)
    # ROS side
    joints: [joint1, joint2]
    frame_id: base_link       # frame of /ft_sensor/wrench (the robot base)
    timing: lock_step         # lock_step | realtime
    realtime_priority: 50     # real time: SCHED_FIFO priority (0: ordinary scheduling)
    cpu_affinity: -1          # the CPU the process runs on (-1: not pinned)
    duration: 10.0            # [s] the node exits at the end of the run
    reply_timeout: 2.0        # [s] lock-step: longest wait for a command
    start_timeout: 30.0       # [s] lock-step: longest wait for the first reply
    stamp_epoch: 0.0          # [s] added to every stamp (1.7e9: stamps like wall time)
    retransmit_after: 0.2     # [s] lock-step: publish the sample again if its reply is late
    command_timeout: 0.05     # [s] real time: an older command is no longer applied
    min_subscribers: 1        # on /joint_states and /ft_sensor/wrench before starting
    clock_subscribers: 0      # on /clock before starting
    publish_truth: true       # the plant's exact state on ~/truth each sample, to score by
    truth_subscribers: 0      # on ~/truth before starting (1 with a recorder of it)
    # the force sensor (defaults: the exact base-frame force on the surface)
    sensor_frame: base        # base | sensor (on link 2, turned by sensor_angle)
    sensor_angle: 0.0         # [rad]
    sensor_sign: on_surface   # on_surface | on_sensor (force_torque_sensor_broadcaster's)
    force_bias: [0.0, 0.0]    # [N] in the published frame
    force_noise: 0.0          # [N] white noise, standard deviation per component
    seed: 0                   # of the noise: a noisy run is reproducible
    force_bandwidth: 0.0      # [Hz] first-order sensor bandwidth (0: ideal)
    force_quantization: 0.0   # [N] resolution (0: none)
    force_delay_samples: 0    # the wrench reports the force of this many samples ago
    # the joint encoders
    joint_quantization: 0.0   # [rad] resolution (0: none)
    velocity_source: measured # measured | differentiated (backward difference, low-passed)
    velocity_cutoff: 200.0    # [Hz] the differentiated velocity's low-pass
    command_delay_samples: 0  # lock-step: the command acts one sample late (0 | 1)
