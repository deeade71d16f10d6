"""Procedural, natural-looking motion with known poses, for the synthetic recordings.

A behaviour plan (walk or trot to a waypoint, stand, graze, turn, raise the arms, reach,
squat, ...) drives a point in the capture volume with limited speed and turning rate; a
gait phase advances with the distance covered. Joint angles are smooth functions of the
gait phase, the speed, the turning rate and the behaviour envelopes, plus slow random
variation; they are clipped to the template's joint limits, so the true poses never pay
the joint-limit cost. The root height follows from ground contact of the feet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter
from scipy.spatial.transform import Rotation

from tracker.body.kinematics import forward_kinematics
from tracker.body.template import Skeleton

__all__ = ["Motion", "simulate_motion"]


@dataclass(frozen=True)
class Motion:
    """True poses of one recording, with the plan that produced them."""

    root: np.ndarray  # (T, 3)
    quaternions: np.ndarray  # (T, n_bodies, 4), (w, x, y, z)
    speed: np.ndarray  # (T,) m/s
    behaviour: list[tuple[int, int, str]]  # (first frame, end frame, kind)


# Behaviours per repertoire: kind -> (probability, duration range in s, target speed m/s)
_REPERTOIRE = {
    "quadruped": {
        "walk": (0.34, (3.0, 8.0), 0.9),
        "trot": (0.18, (2.0, 6.0), 1.8),
        "stand": (0.14, (1.0, 3.0), 0.0),
        "graze": (0.22, (2.0, 5.0), 0.0),
        "turn": (0.12, (1.5, 3.0), 0.0),
    },
    "human": {
        "walk": (0.36, (2.0, 6.0), 1.2),
        "turn": (0.10, (1.0, 2.0), 0.0),
        "raise_arms": (0.12, (2.0, 3.5), 0.0),
        "swing_arms": (0.12, (2.0, 4.0), 0.0),
        "reach": (0.15, (1.5, 3.0), 0.0),
        "squat": (0.15, (2.0, 3.5), 0.0),
    },
    "tiny": {
        "walk": (0.5, (1.0, 3.0), 0.8),
        "raise_arms": (0.25, (1.0, 2.0), 0.0),
        "turn": (0.25, (0.8, 1.5), 0.0),
    },
}
_STRIDE = {"walk": 1.0, "trot": 1.4}  # metres per gait cycle (sheep); humans use 1.4
_MAX_YAW = np.radians(100.0)  # rad/s
_BEND_LAG_S = 0.25  # how long the sheep's trunk takes to bend into a turn


def _smooth_noise(rng, n: int, dims: int, sd: float, tau: float, dt: float) -> np.ndarray:
    """Stationary Ornstein-Uhlenbeck noise, (n, dims), standard deviation ``sd``."""
    a = np.exp(-dt / tau)
    e = rng.standard_normal((n, dims))
    x0 = rng.standard_normal(dims) * sd
    b = sd * np.sqrt(1.0 - a * a)
    return lfilter([b], [1.0, -a], e, axis=0, zi=(a * x0)[None, :])[0]


def _envelope(n: int, ramp: int) -> np.ndarray:
    """0 -> 1 -> 0 over n frames with smooth ramps of ``ramp`` frames."""
    env = np.ones(n)
    r = min(ramp, n // 2)
    if r > 0:
        s = np.linspace(0, 1, r)
        s = s * s * (3 - 2 * s)
        env[:r] = s
        env[n - r :] = s[::-1]
    return env


def _lag(x: np.ndarray, tau: float, dt: float) -> np.ndarray:
    """First-order low-pass of a per-frame signal, starting at its first value."""
    a = np.exp(-dt / tau)
    return lfilter([1.0 - a], [1.0, -a], x, zi=[a * x[0]])[0]


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _plan(rng, n: int, dt: float, kind: str, volume, corner_frames: int):
    """Behaviour schedule and 2-D locomotion: per-frame position, heading, speed, envelopes."""
    rep = _REPERTOIRE[kind]
    kinds = list(rep)
    probs = np.array([rep[k][0] for k in kinds])
    probs /= probs.sum()
    lx, ly = volume
    clip_m = 0.45
    animal = kind == "quadruped"
    # A person keeps to the marked capture volume, well inside the cameras' view; the sheep
    # roams the whole barn and now and then heads for a corner.
    wp_margin = np.array([min(1.0, lx / 4), min(0.8, ly / 4)]) if animal else np.array([1.5, 1.5])

    def waypoint():
        if animal and rng.random() < 0.12:
            return np.array([rng.choice([0.6, lx - 0.6]), rng.choice([0.6, ly - 0.6])])
        return wp_margin + rng.random(2) * (np.array([lx, ly]) - 2 * wp_margin)

    if corner_frames > 0:
        corner = np.array([rng.choice([0.55, lx - 0.55]), rng.choice([0.55, ly - 0.55])])
        pos = corner.copy()
        to_corner = np.arctan2(np.sign(corner[1] - ly / 2), np.sign(corner[0] - lx / 2))
        heading = to_corner + rng.uniform(-0.5, 0.5)
    else:
        pos = wp_margin + rng.random(2) * (np.array([lx, ly]) - 2 * wp_margin)
        heading = rng.uniform(-np.pi, np.pi)

    xy = np.empty((n, 2))
    head = np.empty(n)
    speed = np.empty(n)
    yaw_rate = np.empty(n)
    env = {k: np.zeros(n) for k in kinds}
    env["graze"] = np.zeros(n)
    schedule: list[tuple[int, int, str]] = []

    t, v = 0, 0.0
    while t < n:
        if not schedule and corner_frames > 0:
            b, length = "graze" if "graze" in rep else kinds[0], corner_frames
        else:
            b = str(rng.choice(kinds, p=probs))
            length = int(rng.uniform(*rep[b][1]) / dt)
        leaving = corner_frames > 0 and len(schedule) == 1
        if leaving:  # out of the opening corner, to the middle of the volume
            b, length = kinds[0], int(rep[kinds[0]][1][1] / dt)
        end = min(n, t + max(length, 1))
        target_speed = rep.get(b, (0, 0, 0.0))[2]
        target = waypoint() if target_speed > 0 else None
        if leaving:
            target = np.array([lx, ly]) / 2 + rng.uniform(-0.5, 0.5, 2) * np.array([lx / 4, ly / 4])
        turn_to = heading + rng.choice([-1, 1]) * rng.uniform(np.pi / 2, np.pi)
        start = t
        while t < end:
            if target is not None:
                d = target - pos
                desired = np.arctan2(d[1], d[0])
                if np.hypot(*d) < 0.3:
                    end = t + 1  # reached: next behaviour
            elif b == "turn":
                desired = turn_to
            else:
                desired = heading
            err = _wrap(desired - heading)
            w = float(np.clip(2.5 * err, -_MAX_YAW, _MAX_YAW))
            heading = heading + w * dt
            v_des = target_speed * max(0.0, np.cos(err)) ** 2
            v += (v_des - v) * min(1.0, dt / 0.5)
            pos = pos + v * dt * np.array([np.cos(heading), np.sin(heading)])
            pos = np.clip(pos, clip_m, np.array([lx, ly]) - clip_m)
            xy[t], head[t], speed[t], yaw_rate[t] = pos, heading, v, w
            t += 1
        env[b][start:t] = _envelope(t - start, int(0.6 / dt))
        schedule.append((start, t, b))
    return xy, head, speed, yaw_rate, env, schedule


def _gait_phase(speed, dt, stride):
    return np.cumsum(speed * dt / stride)


def _bump(phase):
    """Swing-phase bump: positive while the limb is carried forward."""
    return np.maximum(0.0, -np.cos(2 * np.pi * phase)) ** 1.5


def _quadruped_angles(speed, yaw_rate, env, dt):
    trot = np.clip((speed - 0.9) / 0.9, 0.0, 1.0)
    moving = np.clip(speed / 0.3, 0.0, 1.0)
    stride = _STRIDE["walk"] + (_STRIDE["trot"] - _STRIDE["walk"]) * trot
    phase = np.cumsum(speed * dt / stride)
    # Lateral-sequence walk blends into a diagonal trot (LH, LF, RH, RF offsets).
    offsets = {
        "lh": 0.0 * trot,
        "lf": 0.25 + 0.25 * trot,
        "rh": 0.5 + 0 * trot,
        "rf": 0.75 + 0.25 * trot,
    }
    amp = moving * (12.0 + 10.0 * trot)
    ang: dict[str, np.ndarray] = {}
    z = np.zeros_like(speed)

    def put(name, x=z, y=z, zz=z):
        ang[name] = np.stack([x, y, zz], axis=1)

    for side in "lr":
        ph = phase + offsets[f"{side}h"]
        pf = phase + offsets[f"{side}f"]
        bh, bf = _bump(ph), _bump(pf)
        put(f"{side}_femur", y=amp * np.sin(2 * np.pi * ph))
        put(f"{side}_tibia", y=moving * (8.0 + (30.0 + 15.0 * trot) * bh))
        put(f"{side}_metatarsus", y=-moving * (5.0 + (27.0 + 13.0 * trot) * bh))
        put(f"{side}_scapula", y=0.4 * amp * np.sin(2 * np.pi * pf))
        put(f"{side}_humerus", y=amp * np.sin(2 * np.pi * pf))
        put(f"{side}_radius", y=-moving * (25.0 + 15.0 * trot) * bf)
        put(f"{side}_metacarpus", y=moving * (45.0 + 25.0 * trot) * bf)
    # The trunk bends into a turn as the turn builds up: the planned yaw rate jumps when a
    # behaviour starts, so the bend follows it through a first-order lag (0.25 s) and steps
    # at most 1.6 degrees per frame at 100 Hz (a raw bend stepped 20 degrees in one frame).
    bend = np.clip(0.35 * np.degrees(_lag(yaw_rate, _BEND_LAG_S, dt)), -20.0, 20.0)
    put("thorax", x=3.0 * moving * np.sin(4 * np.pi * phase), zz=bend)
    graze = env["graze"]
    put("neck", y=105.0 * graze - 10.0 * (1 - graze) * moving, zz=0.3 * bend)
    put("head", y=30.0 * graze)
    roll = 2.5 * moving * np.sin(2 * np.pi * phase)
    pitch = np.zeros_like(speed)
    return ang, pitch, roll


def _human_angles(speed, yaw_rate, env, dt):
    a = np.clip(speed / 1.2, 0.0, 1.2)
    phase = np.cumsum(speed * dt / 1.4)
    squat, reach, raise_, swing = env["squat"], env["reach"], env["raise_arms"], env["swing_arms"]
    ang: dict[str, np.ndarray] = {}
    z = np.zeros_like(speed)

    def put(name, x=z, y=z, zz=z):
        ang[name] = np.stack([x, y, zz], axis=1)

    arm_circle = np.sin(2 * np.pi * 0.7 * np.arange(len(speed)) * dt)
    for k, side in enumerate("lr"):
        sign = 1.0 if side == "l" else -1.0
        ph = phase + 0.5 * k
        swing_leg = np.maximum(0.0, np.cos(2 * np.pi * ph)) ** 2
        thigh_y = -a * 25.0 * np.sin(2 * np.pi * ph) - 95.0 * squat
        shank_y = a * (8.0 + 50.0 * swing_leg) + 110.0 * squat + 3.0
        put(f"{side}_thigh", x=sign * (3.0 + 8.0 * squat), y=thigh_y)
        put(f"{side}_shank", y=shank_y)
        put(f"{side}_foot", y=-0.8 * (thigh_y + shank_y) + 12.0 * a * swing_leg)
        reach_arm = reach if side == "l" else 0.0 * reach
        arm_y = (
            a * 20.0 * np.sin(2 * np.pi * ph)
            - 90.0 * reach_arm
            - 60.0 * squat
            + 55.0 * swing * arm_circle * sign
        )
        put(f"{side}_upper_arm", x=sign * (6.0 + 150.0 * raise_), y=arm_y)
        put(f"{side}_forearm", y=-(15.0 + 15.0 * a) * (1 - reach_arm) - 5.0 * reach_arm)
        put(f"{side}_clavicle", zz=sign * 8.0 * raise_)
    put(
        "upper_trunk",
        y=4.0 * a + 25.0 * reach + 30.0 * squat,
        zz=5.0 * a * np.sin(2 * np.pi * phase),
    )
    put("head", y=-10.0 * squat)
    roll = 2.0 * a * np.sin(2 * np.pi * phase)
    pitch = np.zeros_like(speed)
    return ang, pitch, roll


def _tiny_angles(speed, yaw_rate, env, dt):
    a = np.clip(speed / 0.8, 0.0, 1.2)
    phase = np.cumsum(speed * dt / 1.0)
    ang: dict[str, np.ndarray] = {}
    z = np.zeros_like(speed)
    for k, side in enumerate("lr"):
        sign = 1.0 if side == "l" else -1.0
        ph = phase + 0.5 * k
        x = sign * 70.0 * env["raise_arms"]
        ang[f"{side}_arm"] = np.stack([x, a * 25.0 * np.sin(2 * np.pi * ph), z], axis=1)
    ang["head"] = np.stack([z, 10.0 * a * np.sin(4 * np.pi * phase), z], axis=1)
    return ang, np.zeros_like(speed), 2.0 * a * np.sin(2 * np.pi * phase)


_ANGLES = {"quadruped": _quadruped_angles, "human": _human_angles, "tiny": _tiny_angles}
_GROUND = {"quadruped": 0.05, "human": 0.01}


def simulate_motion(
    skeleton: Skeleton,
    kind: str,
    n_frames: int,
    rate: float,
    volume: tuple[float, float],
    rng: np.random.Generator,
    corner_seconds: float = 0.0,
) -> Motion:
    """True poses for ``n_frames`` of the ``kind`` repertoire inside ``volume``."""
    tpl = skeleton.template
    dt = 1.0 / rate
    xy, heading, speed, yaw_rate, env, schedule = _plan(
        rng, n_frames, dt, kind, volume, int(corner_seconds * rate)
    )
    angles, pitch, roll = _ANGLES[kind](speed, yaw_rate, env, dt)
    idle = _smooth_noise(rng, n_frames, 3 * (tpl.n_bodies - 1), 2.0, 0.6, dt)

    quats = np.zeros((n_frames, tpl.n_bodies, 4))
    yaw_pitch_roll = np.stack([heading, np.radians(pitch), np.radians(roll)], axis=1)
    quats[:, 0] = Rotation.from_euler("ZYX", yaw_pitch_roll).as_quat(scalar_first=True)
    body = tpl.body_of_segment
    for s, seg in enumerate(tpl.segments):
        if seg.parent is None:
            continue
        b = body[s]
        deg = angles.get(seg.name, np.zeros((n_frames, 3))) + idle[:, 3 * (b - 1) : 3 * b]
        rv = np.clip(np.radians(deg), seg.limits[:, 0], seg.limits[:, 1])
        quats[:, b] = Rotation.from_rotvec(rv).as_quat(scalar_first=True)

    root = np.zeros((n_frames, 3))
    root[:, :2] = xy
    if kind in _GROUND:
        bones = forward_kinematics(skeleton, root, quats)
        leaves = [s for s in range(tpl.n_segments) if s not in set(tpl.parent_index)]
        feet = [s for s in leaves if tpl.segments[s].name[:2] in ("l_", "r_")]
        feet = [s for s in feet if "hand" not in tpl.segments[s].name]
        lowest = bones.end[:, feet, 2].min(axis=1)
        if kind == "human":  # the heel sits a little below the ankle
            lowest = np.minimum(lowest, bones.start[:, feet, 2].min(axis=1) - 0.06)
        root[:, 2] = _GROUND[kind] - lowest
    else:
        root[:, 2] = 1.0 + 0.02 * np.sin(2 * np.pi * np.cumsum(speed * dt))
    return Motion(root, quats, speed, schedule)
