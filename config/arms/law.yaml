# The law on an arm (node arc_controller): gains shared by the packaged arms; a robot's
# file (ur5e.yaml, panda.yaml) is read after this one and may override any of them.
# Symbols are the paper's; arc_force_control/core/config/urdf_params.py gives each one's equation.
/**/arc_controller:
  ros__parameters:
    mode: arc                     # arc | drc | ac | hybrid | admittance (baselines)
    sample_period: 0.002          # sample period Delta T of the law [s]
    f_nd_offset: -30.0            # f_nd(t) = f0 + a cos(2 pi f t): offset f0 [N]
    f_nd_amplitude: 10.0          # f_nd(t) amplitude a [N]
    f_nd_frequency: 0.5           # f_nd(t) frequency f [Hz]
    path_radius: 0.05             # [m] a circle on the plane through the start point
    path_speed: 0.05              # speed along the circle [m/s]
    certificate_window: 0.1       # [s] online check of Theorem 1 (0: off)
    filter_omega: 10.0            # corner frequency of the filters of (57) [rad/s]
    d1: 10.0                      # integral weight D_1 (16) [1/s]
    d2: 0.01                      # force feedback gain D_2 (21) [m/(N s)]
    w_f: 0.5                      # weight w_f of V_f (19)
    eps_f: 16.7                   # force robust term accuracy epsilon_f (22) [N/s]
    h_f_eps0: 1.0                 # eps0 of h_f (56) [N/s]
    delta_e: 0.05                 # bound delta_e >= |dPhi_e/dt| (9) [m/s]
    a_p: 0.0                      # compensator A_p (29) [1/s]
    b_p: 1.0                      # compensator B_p (29)
    c_p: 900.0                    # compensator C_p (29) [1/s^2]
    d_p: 60.0                     # compensator D_p (29) [1/s]
    q_xi_p: 1000.0                # Q_xi_p = q S (33), S: nominal M_r, position rows
    null_gain: 2.0                # [1/s] 7 joints: u_n = -k z^T (q - q0)
    omega_z: 40.0                 # [1/s] K_z = omega_z M_r0 (44), M_r0 at home
    omega_rs: 100.0               # [1/s] K_rs = omega_rs M_r0
    phi_z: 1500.0                 # [N m/s] boundary layer of u_rs (metric M_r0)
    disturbance_bound: [20.0, 20.0, 2.0, 2.0]  # |Delta_2| per row group: normal, tangential [N],
                                               # orientation, null space [N m]
    gamma_theta: 1.0e-5           # adaptation rate of theta = 1/K_e
    gamma_beta: 0.2               # Gamma_beta = gamma diag(range^2) over Omega_beta
    gamma_mu: 0.8                 # adaptation rate of mu
    gamma_vartheta: 0.05          # Gamma_vartheta = gamma diag(range^2)
    theta_min: 0.0002             # lower bound of theta = 1/K_e [m/N]
    theta_max: 0.004              # upper bound of theta = 1/K_e [m/N]
    eps_theta: 0.05               # boundary eps_theta of the continuous projection (60)
    mu_min: 0.0                   # lower bound of mu
    mu_max: 0.4                   # upper bound of mu
    theta_hat0: 0.002             # initial theta_hat (1 / k_e_hat(0)) [m/N]
    mu_hat0: 0.0                  # initial mu_hat
    motion_kp: 400.0              # hybrid: PD motion loop stiffness [1/s^2]
    motion_kd: 40.0               # hybrid: PD motion loop damping [1/s]
    hybrid_force_kp: 1.0          # hybrid: PI force gain
    hybrid_force_ki: 40.0         # hybrid: PI force integral gain [1/s]
    hybrid_normal_damping: 60.0   # hybrid: normal velocity damping [1/s]
    admittance_kp: 2500.0         # admittance: its PD loop stiffness [1/s^2]
    admittance_kd: 100.0          # admittance: its PD loop damping [1/s]
    admittance_mass: 1.0          # admittance: virtual mass [kg]
    admittance_damping: 100.0     # admittance: virtual damping [N s/m]
    admittance_stiffness: 0.0     # admittance: virtual stiffness [N/m]
