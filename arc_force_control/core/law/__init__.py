"""
The one law of Section III for every robot, and what it is built from.

The vector law (every mode and both baselines), its force loop and projections, the
filtered desired trajectories, the online certificate of Theorem 1, live references, and
how a robot's configuration becomes a law (``scara_setup``, ``urdf_setup``).
"""
