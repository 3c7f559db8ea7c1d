"""
Numerical core: numpy/scipy, never ROS (no client library, no message type).

One folder per concept: ``models`` (the robots), ``law``, ``safety``, ``sensing``, ``plant``
(the true robots and the offline loops) and ``config``. The URDF arm's modules need the
``arm`` extra: ``models.urdf_model``, ``law.urdf_setup`` and ``plant.mujoco_simulate`` import
pinocchio, ``plant.mujoco_plant`` and ``plant.mujoco_simulate`` MuJoCo, and
``models.task_coordinates.PlaneTask`` imports pinocchio when built (for its log map). The
SCARA path, and importing ``law.vector_law``, ``models.task_coordinates``,
``models.parameter_sets``, ``models.joint_dynamics`` or ``config.urdf_params``, loads neither.

Small-matrix convention of the hot path: a 2-vector is a tuple ``(a, b)`` of floats and a
2x2 matrix a tuple of row tuples ``((a, b), (c, d))``; ``numpy.asarray`` turns either into the
ndarray of the same shape.
"""
