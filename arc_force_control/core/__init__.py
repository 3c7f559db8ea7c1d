"""
Numerical core: numpy/scipy, never ROS (no client library, no message type).

``arm_model`` alone also needs pinocchio (the ``arm`` extra); the SCARA path never imports it.

Small-matrix convention of the hot path: a 2-vector is a tuple ``(a, b)`` of floats and a
2x2 matrix a tuple of row tuples ``((a, b), (c, d))``; ``numpy.asarray`` turns either into the
ndarray of the same shape.
"""
