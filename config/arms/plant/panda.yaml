# The Panda's joints as built, in the plant only (unknown to the law), panda_joint1..7.
# Sources in docs/robots.md ("The plant's joints"). ideal_joints: true gives the URDF's
# ideal joints.
/**/arc_sim:
  ros__parameters:
    ideal_joints: false
    # armature [kg m^2]: MuJoCo Menagerie's franka_emika_panda/panda.xml, 0.1 on every joint
    joint_armature: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
    # friction: identified by Gaz, Cognetti, Oliva, Robuffo Giordano, De Luca, IEEE RA-L
    # 4(4), 2019, per joint phi1 / (1 + exp(-phi2 (qd + phi3))) - phi1 / (1 + exp(-phi2 phi3));
    # the constants as the authors publish them (marcocognetti/FrankaEmikaPandaDynModel)
    joint_phi1: [0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489]     # [N m]
    joint_phi2: [5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336]          # [s/rad]
    joint_phi3: [0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047,
                 0.0035526]                                                       # [rad/s]
    joint_coulomb: [0.0]
    joint_viscous: [0.0]
    joint_coulomb_velocity: 0.02
