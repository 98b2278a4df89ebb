#!/usr/bin/env python3
"""This project's scene in MuJoCo, for a side-by-side speed comparison.

The MJCF is generated from the constants of world/src/robot.rs, scene.rs and
catalogue.rs (copied below): the table, the 5-joint arm with its two slide
fingers, and the stick. The arm is modelled two ways (--arm):

  stiff:   as the world models it: the links are mocap bodies (MuJoCo's
           kinematic bodies) posed every step from the commanded joints by
           forward kinematics; the hand, which must carry what it grasps by
           friction, is driven as Gymnasium-Robotics' Fetch drives its
           gripper: a free body welded to a mocap target (a mocap body has no
           velocity, so its contacts would not drag a grasped object). The
           weld's time constant is 2 dt, the stiffest MuJoCo advises. The
           fingers are force-limited slide actuators on the hand.
  dynamic: the arm as a chain of hinge joints with position servos (the
           world's arm before it was made stiff).

The script prints, as `key: value` lines for bench/side_by_side.sh, for each
arm and solver setting:

  (a) physics steps/s idle: arm at its start pose, stick on the table;
  (b) steps/s holding the stick 20 cm above the table, and the grasp spread:
      the worst hand-frame spread of the stick (the world's
      `hand_frame_spread`: mean over corners of each corner's RMS distance
      from its mean position in the hand frame) over rotate-arm,
      rotate-wrist and pitch-wrist, +-20 deg each, at the world's speeds.

Timing: time.perf_counter around a tight `mujoco.mj_step` loop, one thread,
median of several repeats. With --windows N, also (c) steps/s holding the
stick over N windows of --window-s seconds each (the median window), each
window a run of loops that start again from the stick just grasped: timed
as bench/side_by_side.sh --api times a sim-server process.

    python3 bench/mujoco_scene.py [--arm stiff|dynamic|both] [--settings default|elliptic|both] [--windows N]
"""

import argparse
import math
import statistics
import sys
import time

import mujoco
import numpy as np

# --- Constants of the Rust world ---------------------------------------------
# world/src/robot.rs
SHOULDER_HEIGHT = 0.25
UPPER_ARM = 0.25
FOREARM = 0.25
PALM_OFFSET = 0.08
FINGER_SIZE = (0.06, 0.01, 0.02)  # length, thickness (across the gap), width
GRIP_OFFSET = PALM_OFFSET + FINGER_SIZE[0]
MAX_OPENING = 0.08
START_OPENING = 0.04
START_GRIP_POINT = (0.30, 0.0, 0.25)
JOINT_LIMITS = [(-2.6, 2.6), (-1.9, 1.2), (-0.3, 2.7), (-2.0, 2.0), (-2.9, 2.9)]
# world/src/scene.rs
DT = 0.005
GRAVITY = 9.81
TABLE_HALF = (0.5, 0.6)
TABLE_CENTRE_X = 0.3
FLOOR_HEIGHT = -0.75
ARM_STIFFNESS = 1.0e4  # rapier's acceleration-based motor: 1/s^2
ARM_DAMPING = 200.0  # 1/s
ARM_TORQUE = [400.0, 400.0, 300.0, 150.0, 80.0]  # N m
FINGER_STIFFNESS = 4000.0  # N/m, force-limited slide actuators (the world's fingers before they left the multibody)
FINGER_DAMPING = 20.0  # N s/m
FINGER_MAX_FORCE = 30.0  # N
FINGER_SQUEEZE = 0.0065  # m past the fingers' mean travel: 26 N when centred
# world/src/catalogue.rs: the stick is one bar, 30 x 2.5 x 2.5 cm of wood.
STICK_SIZE = (0.30, 0.025, 0.025)
WOOD_DENSITY = 500.0
WOOD_FRICTION = 1.0
# world/src/world.rs: behavior speeds and timing.
JOINT_SPEED = 1.0  # rad/s, peak of a smoothstep joint move
LIFT_SPEED = 0.12  # m/s
SETTLE_STEPS = 60
SAMPLE_EVERY = 10

# Collision bits, as scene.rs's groups: table, arm (hand included), object.
# Arm links do not collide with each other.
T, A, O = 1, 2, 4

SETTINGS = {
    "default": "",
    "elliptic": 'cone="elliptic" impratio="10"',
}


def box(name, half, pos, density, friction, contype, conaffinity):
    h = " ".join(f"{v:g}" for v in half)
    p = " ".join(f"{v:g}" for v in pos)
    return (
        f'<geom name="{name}" type="box" size="{h}" pos="{p}" density="{density:g}" '
        f'friction="{friction:g} 0.005 0.0001" contype="{contype}" conaffinity="{conaffinity}"/>'
    )


def fingers_xml(arm):
    fl, ft, fw = FINGER_SIZE
    return f"""
              <body name="left_finger">
                <joint name="left_finger" type="slide" axis="0 1 0" range="0 {MAX_OPENING / 2}" limited="true"/>
                {box("left_finger", (fl / 2, ft / 2, fw / 2), (PALM_OFFSET + fl / 2, ft / 2, 0), 4000, **arm)}
              </body>
              <body name="right_finger">
                <joint name="right_finger" type="slide" axis="0 -1 0" range="0 {MAX_OPENING / 2}" limited="true"/>
                {box("right_finger", (fl / 2, ft / 2, fw / 2), (PALM_OFFSET + fl / 2, -ft / 2, 0), 4000, **arm)}
              </body>"""


FINGER_ACTUATORS = f"""
    <position name="left_finger" joint="left_finger" kp="{FINGER_STIFFNESS}" kv="{FINGER_DAMPING}"
              forcerange="{-FINGER_MAX_FORCE} {FINGER_MAX_FORCE}" forcelimited="true"/>
    <position name="right_finger" joint="right_finger" kp="{FINGER_STIFFNESS}" kv="{FINGER_DAMPING}"
              forcerange="{-FINGER_MAX_FORCE} {FINGER_MAX_FORCE}" forcelimited="true"/>"""


def scene_head(model, solver_opts):
    """The MJCF up to the arm: options, the table and the floor (both arms share them)."""
    return f"""
<mujoco model="{model}">
  <compiler angle="radian"/>
  <option timestep="{DT}" gravity="0 0 {-GRAVITY}" integrator="implicitfast" {solver_opts}/>
  <worldbody>
    {box("table", (TABLE_HALF[0], TABLE_HALF[1], 0.025), (TABLE_CENTRE_X, 0, -0.025), 1000, 0.5, T, A | O)}
    {box("floor", (4, 4, 0.05), (TABLE_CENTRE_X, 0, FLOOR_HEIGHT - 0.05), 1000, 0.5, T, O)}"""


def stick_xml(stick_pos, stick_quat):
    """The stick's free body."""
    sp = " ".join(f"{v:g}" for v in stick_pos)
    sq = " ".join(f"{v:g}" for v in stick_quat)
    return f"""<body name="stick" pos="{sp}" quat="{sq}">
      <freejoint/>
      {box("stick", tuple(s / 2 for s in STICK_SIZE), (0, 0, 0), WOOD_DENSITY, WOOD_FRICTION, O, T | A)}
    </body>"""


def mjcf_stiff(solver_opts, stick_pos, stick_quat=(1, 0, 0, 0)):
    """The stiff arm: every link a mocap body, posed by set_arm()."""
    arm = dict(friction=1.0, contype=A, conaffinity=T | O)
    return f"""{scene_head("binding-affordances-stiff", solver_opts)}
    <body name="waist" mocap="true">{box("waist", (0.05, 0.05, 0.11), (0, 0, 0.13), 1000, **arm)}</body>
    <body name="upper_arm" mocap="true">{box("upper_arm", (0.125, 0.03, 0.03), (0.125, 0, 0), 2000, **arm)}</body>
    <body name="forearm" mocap="true">{box("forearm", (0.12, 0.025, 0.025), (0.125, 0, 0), 2000, **arm)}</body>
    <body name="wrist" mocap="true">{box("wrist", (0.015, 0.03, 0.03), (0.015, 0, 0), 2000, **arm)}</body>
    <body name="hand_target" mocap="true"/>
    <body name="hand">
      <freejoint name="hand"/>
      {box("palm", (0.025, 0.055, 0.02), (PALM_OFFSET - 0.025, 0, 0), 2000, **arm)}{fingers_xml(arm)}
    </body>
    {stick_xml(stick_pos, stick_quat)}
  </worldbody>
  <equality>
    <weld body1="hand_target" body2="hand" solref="{2 * DT:g} 1"/>
  </equality>
  <actuator>{FINGER_ACTUATORS}
  </actuator>
</mujoco>
"""


def mjcf(solver_opts, stick_pos, stick_quat=(1, 0, 0, 0)):
    """The scene as MJCF text. Gains are set after loading (see gains())."""
    arm = dict(friction=1.0, contype=A, conaffinity=T | O)
    lim = [f"{lo:g} {hi:g}" for lo, hi in JOINT_LIMITS]
    return f"""{scene_head("binding-affordances", solver_opts)}
    <body name="waist">
      <joint name="waist" type="hinge" axis="0 0 1" range="{lim[0]}" limited="true"/>
      {box("waist", (0.05, 0.05, 0.11), (0, 0, 0.13), 1000, **arm)}
      <body name="upper_arm" pos="0 0 {SHOULDER_HEIGHT}">
        <joint name="shoulder" type="hinge" axis="0 1 0" range="{lim[1]}" limited="true"/>
        {box("upper_arm", (0.125, 0.03, 0.03), (0.125, 0, 0), 2000, **arm)}
        <body name="forearm" pos="{UPPER_ARM} 0 0">
          <joint name="elbow" type="hinge" axis="0 1 0" range="{lim[2]}" limited="true"/>
          {box("forearm", (0.12, 0.025, 0.025), (0.125, 0, 0), 2000, **arm)}
          <body name="wrist" pos="{FOREARM} 0 0">
            <joint name="wrist_pitch" type="hinge" axis="0 1 0" range="{lim[3]}" limited="true"/>
            {box("wrist", (0.015, 0.03, 0.03), (0.015, 0, 0), 2000, **arm)}
            <body name="hand">
              <joint name="wrist_roll" type="hinge" axis="1 0 0" range="{lim[4]}" limited="true"/>
              {box("palm", (0.025, 0.055, 0.02), (PALM_OFFSET - 0.025, 0, 0), 2000, **arm)}{fingers_xml(arm)}
            </body>
          </body>
        </body>
      </body>
    </body>
    {stick_xml(stick_pos, stick_quat)}
  </worldbody>
  <actuator>
    <position name="waist" joint="waist"/>
    <position name="shoulder" joint="shoulder"/>
    <position name="elbow" joint="elbow"/>
    <position name="wrist_pitch" joint="wrist_pitch"/>
    <position name="wrist_roll" joint="wrist_roll"/>{FINGER_ACTUATORS}
  </actuator>
</mujoco>
"""


# --- Kinematics (robot.rs's closed form) --------------------------------------


def solve_ik(target, pitch, roll):
    """Elbow-up joint positions putting the grip point at `target`."""
    waist = math.atan2(target[1], target[0])
    r_grip = math.hypot(target[0], target[1])
    r = r_grip - GRIP_OFFSET * math.cos(pitch)
    dz = target[2] + GRIP_OFFSET * math.sin(pitch) - SHOULDER_HEIGHT
    c2 = (r * r + dz * dz - UPPER_ARM**2 - FOREARM**2) / (2 * UPPER_ARM * FOREARM)
    if not -1.0 <= c2 <= 1.0:
        raise ValueError(f"{target} is out of reach")
    elbow = math.acos(c2)
    phi = math.atan2(-dz, r)
    shoulder = phi - math.atan2(FOREARM * math.sin(elbow), UPPER_ARM + FOREARM * math.cos(elbow))
    return np.array([waist, shoulder, elbow, pitch - shoulder - elbow, roll])


def grip_point(q):
    a1, a12, a = q[1], q[1] + q[2], q[1] + q[2] + q[3]
    r = UPPER_ARM * math.cos(a1) + FOREARM * math.cos(a12) + GRIP_OFFSET * math.cos(a)
    z = SHOULDER_HEIGHT - UPPER_ARM * math.sin(a1) - FOREARM * math.sin(a12) - GRIP_OFFSET * math.sin(a)
    return np.array([r * math.cos(q[0]), r * math.sin(q[0]), z])


def _rot(axis, angle):
    c, s = math.cos(angle), math.sin(angle)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def link_poses(q):
    """scene.rs's link_poses: each link frame's (position, rotation matrix)."""
    steps = [
        ((0, 0, 0), "z", q[0]),
        ((0, 0, SHOULDER_HEIGHT), "y", q[1]),
        ((UPPER_ARM, 0, 0), "y", q[2]),
        ((FOREARM, 0, 0), "y", q[3]),
        ((0, 0, 0), "x", q[4]),
    ]
    pos, rot, out = np.zeros(3), np.eye(3), []
    for offset, axis, angle in steps:
        pos = pos + rot @ np.array(offset, dtype=float)
        rot = rot @ _rot(axis, angle)
        out.append((pos.copy(), rot.copy()))
    return out


# --- The simulation ------------------------------------------------------------


LINKS = ("waist", "upper_arm", "forearm", "wrist", "hand_target")


class Scene:
    def __init__(self, settings, pose, fingers, stick_pos, arm="dynamic"):
        self.stiff = arm == "stiff"
        xml = (mjcf_stiff if self.stiff else mjcf)(SETTINGS[settings], stick_pos)
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        m, d = self.model, self.data
        self.finger_q = [m.joint(n).qposadr[0] for n in ("left_finger", "right_finger")]
        self.finger_v = [m.joint(n).dofadr[0] for n in ("left_finger", "right_finger")]
        self.finger_ctrl = [m.actuator(n).id for n in ("left_finger", "right_finger")]
        self.hand = m.body("hand").id
        self.stick = m.body("stick").id
        if self.stiff:
            self.mocap = [m.body_mocapid[m.body(n).id] for n in LINKS]
            pos, rot = link_poses(pose)[4]
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, rot.flatten())
            a = m.joint("hand").qposadr[0]
            d.qpos[a : a + 3], d.qpos[a + 3 : a + 7] = pos, quat
        else:
            self.arm_q = [m.joint(n).qposadr[0] for n in ("waist", "shoulder", "elbow", "wrist_pitch", "wrist_roll")]
            d.qpos[self.arm_q] = solve_ik(START_GRIP_POINT, math.pi / 2, 0.0)
            self.gains()
            d.qpos[self.arm_q] = pose
        d.qpos[self.finger_q] = fingers
        self.cmd = np.array(pose, dtype=float)
        self.set_arm(self.cmd)
        d.ctrl[self.finger_ctrl] = fingers
        mujoco.mj_forward(m, d)

    def arm(self):
        """The arm's joint positions: the commanded ones for the stiff arm."""
        return self.cmd if self.stiff else self.data.qpos[self.arm_q]

    def gains(self):
        """Position gains as rapier's acceleration-based motor: stiffness and
        damping times each joint's own inertia (the mass matrix's diagonal at
        the start pose), with the torque limits of scene.rs."""
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        for i, name in enumerate(("waist", "shoulder", "elbow", "wrist_pitch", "wrist_roll")):
            a = m.actuator(name).id
            inertia = full[m.joint(name).dofadr[0], m.joint(name).dofadr[0]]
            kp, kv = ARM_STIFFNESS * inertia, ARM_DAMPING * inertia
            m.actuator_gainprm[a, 0] = kp
            m.actuator_biasprm[a, 1:3] = (-kp, -kv)
            m.actuator_forcelimited[a] = 1
            m.actuator_forcerange[a] = (-ARM_TORQUE[i], ARM_TORQUE[i])

    def set_arm(self, q):
        self.cmd = np.array(q, dtype=float)
        if self.stiff:
            quat = np.zeros(4)
            for i, (pos, rot) in zip(self.mocap, link_poses(self.cmd)):
                self.data.mocap_pos[i] = pos
                mujoco.mju_mat2Quat(quat, rot.flatten())
                self.data.mocap_quat[i] = quat
        else:
            self.data.ctrl[0:5] = self.cmd

    def step(self, n=1):
        for _ in range(n):
            mujoco.mj_step(self.model, self.data)

    def squeeze(self):
        """Drive both fingers FINGER_SQUEEZE past their mean travel (the world's
        finger motors before the fingers left its multibody)."""
        mean = self.data.qpos[self.finger_q].mean()
        self.data.ctrl[self.finger_ctrl] = mean - FINGER_SQUEEZE

    def tracking_error(self):
        return np.max(np.abs(self.arm() - self.cmd))

    def settle(self, on_step=None):
        for _ in range(SETTLE_STEPS):
            if self.tracking_error() < 0.004:
                break
            self.step()
            if on_step:
                on_step()

    def stick_in_hand(self):
        """The stick's corners in the hand frame (8 x 3)."""
        d = self.data
        hp, hr = d.xpos[self.hand], d.xmat[self.hand].reshape(3, 3)
        op, orr = d.xpos[self.stick], d.xmat[self.stick].reshape(3, 3)
        half = np.array(STICK_SIZE) / 2
        signs = np.array([[sx, sy, sz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)])
        world = op + (signs * half) @ orr.T
        return (world - hp) @ hr

    def stick_from_grip(self):
        """The stick's centre minus the grip point (m, world frame)."""
        return self.data.xpos[self.stick] - grip_point(self.arm())

    def joint_move(self, target):
        """world.rs's joint_move: smoothstep path at JOINT_SPEED peak, then
        settle; returns the samples (every SAMPLE_EVERY steps, first and last)."""
        start = self.cmd.copy()
        span = np.max(np.abs(target - start))
        steps = max(1, math.ceil(1.5 * span / JOINT_SPEED / DT))
        samples = [self.stick_in_hand()]
        count = [0]

        def record():
            count[0] += 1
            if count[0] % SAMPLE_EVERY == 0:
                samples.append(self.stick_in_hand())

        for i in range(1, steps + 1):
            t = i / steps
            self.set_arm(start + (target - start) * t * t * (3 - 2 * t))
            self.step()
            record()
        self.settle(record)
        if count[0] % SAMPLE_EVERY:
            samples.append(self.stick_in_hand())
        return np.array(samples)

    def line(self, goal):
        """Straight-line move of the grip point at LIFT_SPEED, pitch and roll kept."""
        q = self.cmd
        pitch, roll = q[1] + q[2] + q[3], q[4]
        start = grip_point(q)
        steps = max(1, math.ceil(np.linalg.norm(goal - start) / LIFT_SPEED / DT))
        for i in range(1, steps + 1):
            self.set_arm(solve_ik(start + (goal - start) * i / steps, pitch, roll))
            self.step()
        self.settle()


def spread(samples):
    """world.rs's hand_frame_spread: mean over corners of the RMS distance
    of each corner from its mean position (m)."""
    dev = samples - samples.mean(axis=0)
    return float(np.mean(np.sqrt(np.mean(np.sum(dev**2, axis=2), axis=0))))


def rate(scene, steps, repeats):
    """Median steps/s of a tight mj_step loop."""
    m, d = scene.model, scene.data
    step = mujoco.mj_step
    rates = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(steps):
            step(m, d)
        rates.append(steps / (time.perf_counter() - t))
    return statistics.median(rates)


STICK_ON_TABLE = (0.30, 0.0, STICK_SIZE[2] / 2)


def idle(settings, steps, repeats, arm):
    s = Scene(settings, solve_ik(START_GRIP_POINT, math.pi / 2, 0.0), START_OPENING / 2, STICK_ON_TABLE, arm)
    s.step(200)
    return rate(s, steps, repeats)


def grasped(settings, arm):
    """Fingers around the stick on the table, closed, lifted 20 cm."""
    # Fingertips 3 mm above the table, hand pointing down, fingers across the
    # stick (which lies along x): the stick is between the fingers at start.
    down = solve_ik((STICK_ON_TABLE[0], 0.0, 0.003), math.pi / 2, 0.0)
    s = Scene(settings, down, START_OPENING / 2, STICK_ON_TABLE, arm)
    s.step(100)
    for _ in range(60):  # close-gripper: squeeze past the mean travel
        s.squeeze()
        s.step()
    s.line(np.array([STICK_ON_TABLE[0], 0.0, 0.20]))
    s.step(100)
    return s


def holding(settings, steps, repeats, arm):
    """Steps/s holding the stick, how far (cm) it slid relative to the grip
    point over the timed steps, and whether it is still between the fingers."""
    s = grasped(settings, arm)
    before = s.stick_from_grip()
    steps_per_s = rate(s, steps, repeats)
    after = s.stick_from_grip()
    return steps_per_s, np.linalg.norm(after - before) * 100, np.linalg.norm(after) < 0.04


def windows(settings, steps, count, seconds, arm):
    """Median steps/s over `count` windows of `seconds` each, holding the
    stick: loops of `steps` steps, each from the state just after the grasp
    (copied back, inside the timing), until the window's time is up."""
    s = grasped(settings, arm)
    m, d = s.model, s.data
    start = mujoco.MjData(m)
    mujoco.mj_copyData(start, m, d)
    step, copy = mujoco.mj_step, mujoco.mj_copyData
    rates = []
    for _ in range(count):
        done = 0
        t = time.perf_counter()
        while True:
            copy(d, m, start)
            for _ in range(steps):
                step(m, d)
            done += steps
            elapsed = time.perf_counter() - t
            if elapsed >= seconds:
                break
        rates.append(done / elapsed)
    held = np.linalg.norm(s.stick_from_grip()) < 0.04
    return statistics.median(rates), held


def shaken(settings, arm):
    """The worst hand-frame spread (cm) over rotate-arm, rotate-wrist and
    pitch-wrist, +-20 deg each, and whether the stick is still held."""
    s = grasped(settings, arm)
    worst = 0.0
    for joint, delta in ((0, 20), (4, 20), (3, -20), (0, -20), (4, -20), (3, 20)):
        target = s.cmd.copy()
        target[joint] += math.radians(delta)
        worst = max(worst, spread(s.joint_move(target)))
    return worst * 100, np.linalg.norm(s.stick_from_grip()) < 0.04


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arm", choices=["stiff", "dynamic", "both"], default="both")
    ap.add_argument("--settings", choices=["default", "elliptic", "both"], default="both")
    ap.add_argument("--steps", type=int, default=2000, help="steps per timed loop")
    ap.add_argument("--repeats", type=int, default=7, help="timed loops per figure (median)")
    ap.add_argument("--windows", type=int, default=0, help="timed windows holding the stick (0: none)")
    ap.add_argument("--window-s", type=float, default=2.0, help="seconds per window")
    args = ap.parse_args()
    if args.steps < 1 or args.repeats < 1 or args.windows < 0 or not 0 < args.window_s <= 600:
        ap.error("--steps and --repeats must be at least 1, --windows at least 0, --window-s in (0, 600]")
    names = ["default", "elliptic"] if args.settings == "both" else [args.settings]
    arms = ["stiff", "dynamic"] if args.arm == "both" else [args.arm]
    print(f"engine: mujoco {mujoco.__version__}")
    for arm, name in [(a, n) for a in arms for n in names]:
        opts = SETTINGS[name] or "pyramidal cones, impratio 1"
        print(f"[{arm} {name}]")
        print(f"settings: {opts.replace('=', ' ').replace(chr(34), '')}, Newton, implicitfast, dt {DT}")
        print(f"steps_per_s_idle: {idle(name, args.steps, args.repeats, arm):.0f}")
        sps, slip, held = holding(name, args.steps, args.repeats, arm)
        print(f"steps_per_s_grasping: {sps:.0f}")
        print(f"hold_slip_cm: {slip:.2f} over {args.steps * args.repeats} steps")
        print(f"hold_held: {'yes' if held else 'no'}")
        if args.windows:
            sps, held = windows(name, args.steps, args.windows, args.window_s, arm)
            print(f"steps_per_s_grasping_windows: {sps:.0f} (median of {args.windows} windows of {args.window_s:g} s)")
            print(f"windows_held: {'yes' if held else 'no'}")
        worst, held = shaken(name, arm)
        print(f"grasp_spread_cm: {worst:.2f}")
        print(f"grasp_held: {'yes' if held else 'no'}")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
