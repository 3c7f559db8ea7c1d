# The UR5e's joints as built, in the plant only (unknown to the law), in the URDF's joint
# order: shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3. Sources in
# docs/robots.md ("The plant's joints"). ideal_joints: true gives the URDF's ideal joints.
/**/arc_sim:
  ros__parameters:
    ideal_joints: false
    # armature [kg m^2]: MuJoCo Menagerie's universal_robots_ur5e/ur5e.xml, 0.1 on every joint
    joint_armature: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
    # friction: an ASSUMPTION, not measured values (Universal Robots publishes none):
    # Coulomb about 3.5 % of each joint's effort limit (150, 28 N m), and a viscous slope
    # that adds as much again at 2.5 rad/s (the velocity limit is pi rad/s)
    joint_coulomb: [5.0, 5.0, 5.0, 1.0, 1.0, 1.0]          # [N m]
    joint_viscous: [2.0, 2.0, 2.0, 0.4, 0.4, 0.4]          # [N m s/rad]
    joint_coulomb_velocity: 0.02                           # [rad/s] smooth through zero
    joint_phi1: [0.0]
    joint_phi2: [0.0]
    joint_phi3: [0.0]
