# The law on a Franka Panda (7 joints): the robot, its surface and the law's gains
# (arc_force_control/core/config/urdf_params.py: ArmConfig, ArmControllerConfig).
# The tool tip presses on a horizontal table through the tip's position at `home`.
# The controller and the arm sim both read the robot's description: one section each, the
# same values (a test checks that they agree). Every package file keys a node by
# /**/<name> alone, so a cell file of yours read after them wins (docs/nodes.md).
/**/arc_controller:
  ros__parameters:
    robot: panda
    tool_frame: tool_tip
    ft_frame: ft_sensor
    base_frame: panda_link0
    home: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966,
           0.7853981633974483]   # [rad] Franka's ready pose, tool down
    plane_normal: [0.0, 0.0, 1.0]
    plane_tangent: [1.0, 0.0, 0.0]
    unknown: payload
    payload_mass_min: 0.0
    payload_mass_max: 3.0       # [kg] the Panda's rated payload
    payload_com_min: [-0.05, -0.05, -0.1]
    payload_com_max: [0.05, 0.05, 0.0]
    payload_inertia_max: 0.02
    # the least rotor inertia reflected to each joint [kg m^2] the safety layer's stop servo
    # and plausibility bounds may count on (the law's model has none). No vendor publishes
    # it, so none is assumed; set it from your arm's data, no higher than its joints have
    # (a stop that counts on inertia the arm lacks is unstable: docs/real_arm.md)
    armature_min: [0.0]
/**/arc_sim:   # the same values as above
  ros__parameters:
    robot: panda
    tool_frame: tool_tip
    ft_frame: ft_sensor
    base_frame: panda_link0
    home: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966,
           0.7853981633974483]
    plane_normal: [0.0, 0.0, 1.0]
    plane_tangent: [1.0, 0.0, 0.0]
    unknown: payload
    payload_mass_min: 0.0
    payload_mass_max: 3.0
    payload_com_min: [-0.05, -0.05, -0.1]
    payload_com_max: [0.05, 0.05, 0.0]
    payload_inertia_max: 0.02
    armature_min: [0.0]
