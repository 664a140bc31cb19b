"""Quickstart: the paper's experiment from the Python API, in a few lines.

Builds the default stand-in path with the paper's timing, runs the online-trained network
on the kinematic robot, and prints the tracking errors in mm and degrees.
"""

import math

import mecanum
from mecanum.paths import get

traj = mecanum.make_trajectory(get("default"), profile="paper", max_speed=0.3, dt=0.1)
result = mecanum.simulate(traj, mecanum.NeuralController(hidden=3, learning_rate=1.0))
m = result.metrics()
print(f"{m['steps']} steps: max |e_x| {1e3 * m['max_abs_ex_m']:.2f} mm, max |e_y| {1e3 * m['max_abs_ey_m']:.2f} mm, "
      f"max |e_phi| {math.degrees(m['max_abs_ephi_rad']):.3f} deg")
