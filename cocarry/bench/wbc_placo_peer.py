"""PlaCo peer of ``cocarry bench wbc``: the same Talos problem, one tick per request.

Runs *inside PlaCo's own virtual environment* (PlaCo pins an older Pinocchio),
as a subprocess of :mod:`cocarry.bench.wbc`; it imports nothing from cocarry.
Protocol over stdin/stdout, one JSON object per line:

* first line in: ``{"urdf": path, "q": [...], "dt": s, "mu": -, "foot": [length, width],
  "com_target": [x, y, z], "uprights": [{"frame": link, "weight": -, "kp": 1/s^2}...]}``;
  answer ``{"ready": true}``;
* then ``tick`` -> ``{"t": seconds, "fz": newtons}`` (PlaCo's own tick time:
  update the kinematics, build and solve, integrate; and the vertical contact
  force, a check that both sides solve the same problem), ``quit`` -> exit.

Problem: two planar foot contacts, CoM task, posture task, the two wrists held
together by a hard relative-frame task, torque, joint and velocity limits, and
one orientation task per ``"uprights"`` entry keeping its link upright (the torso
and the pelvis, as cocarry's controller has). PlaCo's contacts are its own
planar-contact formulation (a 6D wrench with ZMP and friction constraints), not
the paper's generator weights.
"""

import json
import os
import re
import sys
import time

import numpy as np
import placo


def _robot(urdf: str) -> "placo.RobotWrapper":
    with open(urdf) as f:
        text = f.read()
    text = re.sub(r"<visual>.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"<collision>.*?</collision>", "", text, flags=re.S)
    return placo.RobotWrapper(os.path.dirname(urdf), placo.Flags.ignore_collisions, text)


def main() -> None:
    setup = json.loads(sys.stdin.readline())
    robot = _robot(setup["urdf"])
    robot.state.q = np.array(setup["q"])
    robot.state.qd = np.zeros(robot.model.nv)
    robot.update_kinematics()
    solver = placo.DynamicsSolver(robot)
    solver.dt = setup["dt"]
    solver.mask_fbase(False)
    solver.enable_torque_limits(True)
    solver.enable_joint_limits(True)
    solver.enable_velocity_limits(True)
    keep = []  # the bindings do not keep tasks alive
    contacts = []
    for side in ("left", "right"):
        frame = f"{side}_sole_link"
        task = solver.add_frame_task(frame, robot.get_T_world_frame(frame))
        task.configure(frame, "hard", 1.0)
        contact = solver.add_planar_contact(task)
        contact.length, contact.width = setup["foot"]
        contact.mu = setup["mu"]
        keep += [task, contact]
        contacts.append(contact)
    com = solver.add_com_task(np.array(setup["com_target"]))
    com.configure("com", "soft", 100.0)
    posture = solver.add_joints_task()
    posture.set_joints({name: robot.get_joint(name) for name in robot.joint_names()})
    posture.configure("posture", "soft", 0.1)
    a, b = "arm_left_7_link", "arm_right_7_link"
    hold = solver.add_relative_frame_task(a, b, robot.get_T_a_b(a, b))
    hold.configure("hold", "hard", 1.0, 1.0)
    keep += [com, posture, hold]
    for task in setup.get("uprights", []):
        upright = robot.get_T_world_frame(task["frame"])[:3, :3]
        orientation = solver.add_orientation_task(task["frame"], upright)
        orientation.configure(task["frame"], "soft", task["weight"])
        orientation.kp = task["kp"]
        keep.append(orientation)
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        if line.strip() != "tick":
            break
        t0 = time.perf_counter()
        robot.update_kinematics()
        solver.solve(True)
        dt = time.perf_counter() - t0
        fz = float(sum(c.wrench[2] for c in contacts))
        print(json.dumps({"t": dt, "fz": fz}), flush=True)


if __name__ == "__main__":
    main()
