"""Your own Bezier path: sample it under both profiles and compare the network with the reference law."""

import math

import mecanum
from mecanum.controllers import ReferenceController

curve = mecanum.Bezier([[0, 0], [1.0, 0.0], [1.5, 1.0], [2.5, 1.0], [3.0, 0.0], [4.0, 0.5]])
print(f"length {curve.length():.3f} m, smallest turning radius "
      f"{1 / max(abs(curve.curvature(u)) for u in [i / 500 for i in range(501)]):.3f} m")
for profile in ("paper", "arc_length"):
    traj = mecanum.make_trajectory(curve, profile)
    for ctl in (mecanum.NeuralController(), ReferenceController()):
        res = mecanum.simulate(traj, ctl, initial_pose=(0.05, -0.05, 0.1))
        late = slice(len(res) // 4, None)  # after the initial offset has been corrected
        e = (res["ex"][late] ** 2 + res["ey"][late] ** 2) ** 0.5
        print(f"{profile:>10} {ctl.name:>9}: from a 7 cm offset, max |e| after the first quarter "
              f"{1e3 * e.max():.2f} mm, max |e_phi| {math.degrees(abs(res['ephi'][late]).max()):.3f} deg")
