"""
The plants and their offline loops: the SCARA's closed form and the MuJoCo arm.

``scara_plant`` and ``mujoco_plant`` integrate the true robot on its surface; each
``*_simulate`` module is the sampled system around its plant and the offline closed loop.
"""
