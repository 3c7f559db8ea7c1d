"""
Robot models as peers: the SCARA's closed form and any URDF arm through pinocchio.

One interface (``robot_model``): what a robot gives the law, the safety layer and the
certificate. The robot's task coordinates, its joint dynamics and parameter set, and the
surfaces it presses on.
"""
