"""
The one safety layer for every robot: the guard, the task's supervisor and their parts.

Input plausibility, the latched stop that holds the arm, contact, the law's faults, the
output stage, the approach and retract; and the SCARA's sensor side on that layer.
"""
