# The ARC motion and force controller (node arc_controller), Section IV's values.
# Symbols are the paper's; equation numbers in arc_force_control/core/config/params.py.
/**/arc_controller:
  ros__parameters:
    mode: arc                 # arc | drc | ac | hybrid | admittance (baselines)
    sample_period: 0.002      # [s] Delta T
    # desired trajectories r_pd = 0.14 (1 - cos 2 pi t), f_nd = -40 + 20 cos 2 pi t
    r_pd_amplitude: 0.14
    r_pd_frequency: 1.0
    f_nd_offset: -40.0
    f_nd_amplitude: 20.0
    f_nd_frequency: 1.0
    filter_omega: 10.0        # [rad/s] critically damped filters for r_pr, f_nr
    # force loop
    d1: 10.0
    d2: 0.01
    w_f: 0.5
    eps_f: 16.7
    h_f_eps0: 1.0
    delta_e: 0.05
    # motion compensator: integrator
    a_p: 0.0
    b_p: 1.0
    c_p: 100.0
    d_p: 20.0
    q_xi_p: 5000.0
    # backstepping and robust term
    k_z: [200.0, 400.0]
    k_rs: [600.0, 600.0]
    phi_z: 1500.0
    disturbance_bound: 45.0
    certificate_window: 0.1   # [s] online check of Theorem 1: (53) over this window
    max_condition: 500.0      # cond_1(J_r) the law runs at: beyond, near the singularity (ours)
    # adaptation rates
    gamma_theta: 1.0e-5
    gamma_beta: [4.0, 0.2, 0.2]
    gamma_mu: 0.8
    gamma_vartheta: [2.0e+7, 2.0e+6, 2.0e+6]
    # parameter sets and projection
    theta_min: 0.0002
    theta_max: 0.004
    theta_n: 0.0021
    w_theta: 526.3157894736842   # 1 / 0.0019
    eps_theta: 0.05
    beta_min: [1.0, 0.05, 0.05]
    beta_max: [6.0, 0.8, 1.2]
    mu_min: 0.0
    mu_max: 0.4
    vartheta_min: [250.0, 12.5, 12.5]
    vartheta_max: [30000.0, 4000.0, 6000.0]
    # initial estimates
    theta_hat0: 0.002         # 1 / k_e_hat(0) = 1 / 500
    beta_hat0: [1.8, 0.1, 0.1]
    mu_hat0: 0.0
    vartheta_hat0: [900.0, 50.0, 50.0]
    # classic baselines (mode hybrid | admittance; arc_force_control/core/baselines.py):
    # their gains from `make tune` (docs/tuning.md, config/tuned/), nominal model = the
    # initial estimates above
    motion_kp: 2046.66        # [1/s^2] hybrid: PD motion loop (omega = 45.2 rad/s)
    motion_kd: 90.48          # [1/s]   critically damped
    hybrid_force_kp: 10.38    # PI on the force error, with f_nr fed forward
    hybrid_force_ki: 442.0    # [1/s]
    hybrid_normal_damping: 525.5  # [1/s] normal velocity damping
    admittance_kp: 132714.0   # [1/s^2] admittance: its PD loop (omega = 364 rad/s)
    admittance_kd: 728.6      # [1/s]   critically damped
    admittance_mass: 1.665    # [kg] virtual mass along the normal
    admittance_damping: 127.7 # [N s/m]
    admittance_stiffness: 0.0 # [N/m] (0: the force error is integrated away)
    # ROS side
    joints: [joint1, joint2]  # effort command order; JointState.name decides the input order
    timing: lock_step         # lock_step | realtime (500 Hz timer on the latest inputs)
    autostart: true           # configure + activate at start-up; false: lifecycle services
    input_qos: reliable       # reliable | best_effort (also matches sensor-data publishers)
    pair_tolerance: 1.0e-4    # [s] a joint state and a wrench this close make one sample
    hardware_id: scara        # of the /diagnostics status
    internals_every: 10       # ~/internals on every N-th sample (1: all, for an exact analysis)
    realtime_priority: 50     # real time: SCHED_FIFO priority (0: ordinary scheduling)
    cpu_affinity: -1          # the CPU the process runs on (-1: not pinned)
    # the SCARA's joint limits (what an arm's URDF gives its safety layer)
    torque_limits: [300.0, 100.0]  # [N m] beyond: saturated and counted (study peaks 182, 36)
    joint_position_min: [-2.8, -2.8]   # [rad] workspace
    joint_position_max: [2.8, 2.8]     # [rad]
    max_joint_velocity: [10.0, 10.0]   # [rad/s] faster: the stop (Section IV: 5.3)
    singularity_margin: 0.05           # [rad] q2 this close to 0 or +-pi: the stop
    # the safety layer, the same for every robot (core/safety/guard.py, docs/faults.md)
    torque_limit_scale: 1.0   # torque limits = this x the joint limits' efforts
    torque_fault_factor: 3.0  # beyond 3 x the limit: a fault, the stop latches
    safe_command: hold        # a refused sample (a glitch): hold (the last torque) | zero
    refusal_stop_samples: 25  # ... this many in a row latch the stop
    safe_reaction: hold       # the latched stop: hold | brake | zero (core/safety/stop.py)
    stop_bandwidth: 100.0     # [rad/s] the stop's joint servo (K = w^2 M, D = 2 w M)
    stop_delay_samples: 2     # ... stable with this many samples of command delay
    stop_deceleration: 40.0   # [rad/s^2] the stop's ramp; stop now if it would end ...
    stop_margin: 0.05         # [rad] ... closer than this to a limit
    stop_relief_force: 0.0    # [N] the stop moves out along the normal above this (0: max |f_nd|)
    stop_relief_speed: 0.01   # [m/s]
    stop_relief_travel: 0.01  # [m] at most
    stop_yields: true         # the rotating line moves into a stopped SCARA: give way above the ceiling
    blind_hold: 0.05          # [s] without joint states: the last gravity torque, then zero
    end_reaction: zero        # deactivation, error, exit: zero at once (a SCARA gravity does not load;
                              # a held one would be pressed by its rotating surface) | stop_then_zero | ...
    end_hold: 0.3             # [s] the stop before the end command
    input_timeout_samples: 25 # watchdog: 50 ms without new inputs latches the stop
    velocity_limit_scale: 1.0 # a joint faster than this x its velocity limit: the stop
    acceleration_factor: 2.0  # velocity jumps beyond this x what the efforts give: refused
    max_surface_distance: 0.1 # [m] the tool farther from the surface line: the stop
    max_force: 1000.0         # [N] sensor range; beyond it: the stop (Section IV: 73)
    max_force_rate: 1.0e+5    # [N/s] force jumps (Section IV: 2.1e4)
    jump_tolerance_position: 0.01   # [rad] noise allowance of the jump bounds
    jump_tolerance_velocity: 0.5    # [rad/s]
    jump_tolerance_force: 10.0      # [N]
    frozen_wrench_samples: 25 # a force reading unchanged this long while the tool moves: the stop
    frozen_force_tolerance: 0.0     # [N]
    frozen_zero_exempt: false # true only for an exact simulated sensor (reads 0 in free air)
    frozen_travel: 0.0005     # [m]
    frozen_joint_samples: 25  # a joint state unchanged this long while moving: the stop
    max_stamp_skew: 0.0025    # [s] real time: joint state and wrench used together (1.25 T)
    max_stamp_lead: 1.0       # [s] further ahead of the last sample: a clock jump ...
    clock_jump_samples: 5     # ... taken once this many consecutive samples confirm it
    max_integration_samples: 5.0  # the law integrates over the stamps' dt, at most 5 T
    contact_lost_force: 0.0   # [N] f_n >= this: no contact
    contact_force: -0.5       # [N] f_n <= this: contact (the gap is the hysteresis)
    contact_debounce_samples: 3   # samples that change the contact state
    wrong_sign_force: 4.0     # [N] allowance of the wrong-sign / wrong-frame CUSUMs ...
    wrong_sign_evidence: 50.0 # [N] ... whose sum latches the stop (core/safety/wrench_check.py)
    friction_cone_ratio: 1.0  # largest |f_t| / |f_n| the surface can exert
    max_contact_force: 0.0    # [N] force ceiling on |F|; 0: 2 x the largest |f_nd| (IV: 120)
    # force/torque sensor front end (arc_force_control/core/sensing/ft_sensor.py)
    wrench_frame: base        # base | sensor (on link 2, force_torque_sensor_broadcaster)
    wrench_frame_id: base_link  # a wrench in another frame is refused
    sensor_angle: 0.0         # [rad] sensor x axis from link 2
    wrench_sign: on_surface   # on_surface | on_sensor (the force on the sensor)
    tare_samples: 100         # averaged by ~/tare into the bias
    force_filter: 'off'       # off | first_order | second_order
    force_filter_cutoff: 30.0 # [Hz]
    # the phases around the law, the same for every robot (core/safety/supervisor.py)
    start_phase: contact      # contact (Section IV) | approach (start off the surface)
    approach_speed: 0.01      # [m/s] at most; max_impact_force may lower it
    max_impact_force: 10.0    # [N] first-contact peak on the stiffest allowed surface
    approach_contact_force: -1.0  # [N] first contact: the mean of f_n less its tare ...
    approach_debounce_samples: 2  # ... for this many samples
    approach_average_samples: 8   # the detector judges the mean of this many samples
    approach_tare_samples: 100    # the tare: mean f_n of this many still samples
    approach_noise_factor: 5.0    # the threshold: at least this x the tare's noise
    approach_still_travel: 1.0e-4 # [m] still enough for the tare
    approach_max_travel: 0.02     # [m] this far in without contact: the stop
    approach_ramp: 0.2            # [s] the approach speed's minimum-jerk rise
    approach_gain: 10.0           # [1/s] k of the loop's held rows
    approach_settle: 0.3          # [s] held at least this long before moving in
    max_rate: 0.05                # [m/s] largest rate a held row is corrected with
    handoff_fade: 0.5             # [s] the loop's integral fades into the law
    approach_bandwidth: 100.0     # [rad/s] omega_a of the loop
    retract_gap: 0.01         # [m]
    retract_speed: 0.01       # [m/s]
    task_duration: 0.0        # [s] in contact, then retract (0: only on ~/retract)
    # live references (core/law/references.py)
    reference_force_step: 5.0     # [N] larger force reference changes are ramped ...
    reference_force_rate: 40.0    # [N/s] ... at this peak rate
    reference_motion_step: 0.005  # [m] larger motion reference changes are ramped ...
    reference_motion_speed: 0.05  # [m/s] ... at this peak speed
