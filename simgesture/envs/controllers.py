"""Vehicle controllers: velocity commands in, actuator controls out.

Written on plain Python floats on purpose: with arrays this small, NumPy's per-call overhead
(~100 µs for the whole cascade) would dominate a physics step that costs ~3 µs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from simgesture.rotation import wrap_angle, yaw_of

GRAVITY = 9.81


def _clamp(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


def _slew(current: float, target: float, max_change: float) -> float:
    return current + _clamp(target - current, -max_change, max_change)


@dataclass(frozen=True)
class QuadrotorParams:
    """Physical constants and gains of the quadrotor and its cascaded velocity controller."""

    mass: float = 1.3  # kg, matches assets/quadrotor
    inertia: tuple[float, float, float] = (0.0145, 0.0145, 0.026)  # kg m^2
    arm_offset: float = 0.124  # m, rotor x and y offset from the centre (X frame)
    yaw_coefficient: float = 0.0165  # m, reaction torque per newton of thrust
    max_rotor_thrust: float = 11.0  # N
    idle_thrust: float = 0.3  # N per rotor while armed on the ground
    max_tilt: float = math.radians(35.0)  # limits horizontal acceleration
    max_horizontal_accel: float = 4.0  # m/s^2, reference shaping
    max_vertical_accel: float = 3.0  # m/s^2, reference shaping
    max_yaw_accel: float = 6.0  # rad/s^2, reference shaping
    reference_time_constant: float = 0.3  # s, how fast the velocity reference follows
    position_gain: float = 1.0  # 1/s: pulls the reference back after disturbances
    velocity_gain: float = 6.0  # 1/s
    leash: float = 0.5  # m: largest tracked position error (no wind-up when blocked)
    yaw_leash: float = 0.6  # rad
    attitude_frequency: tuple[float, float, float] = (14.0, 14.0, 6.0)  # rad/s, natural
    attitude_damping: float = 0.85


class QuadrotorVelocityController:
    """Cascaded controller: world-frame velocity + yaw rate → motor thrusts.

    velocity command → shaped reference (acceleration-limited, integrated to a position
    reference, so a zero command holds position) → desired acceleration → collective thrust and
    attitude (thrust direction + heading) → body torques (geometric attitude PD) → X-frame motor
    mixing with saturation that gives up yaw first, then collective, to keep roll/pitch authority.
    """

    def __init__(self, params: QuadrotorParams, dt: float) -> None:
        self.params = params
        self.dt = dt
        p = params
        self._kr = tuple(w * w for w in p.attitude_frequency)
        self._kw = tuple(2.0 * p.attitude_damping * w for w in p.attitude_frequency)
        # Hot-path constants, looked up once (this runs every control step).
        self._accel_limits = (p.max_horizontal_accel, p.max_horizontal_accel, p.max_vertical_accel)
        self._inv_tau = 1.0 / p.reference_time_constant
        self._tan_tilt = math.tan(p.max_tilt)
        self.reset((0.0, 0.0, 0.0), 0.0)

    def reset(self, position: tuple[float, float, float], yaw: float) -> None:
        """Hold ``position`` and ``yaw``: references start at the current state."""
        self.ref_position = list(position)
        self.ref_velocity = [0.0, 0.0, 0.0]
        self.ref_yaw = yaw
        self.ref_yaw_rate = 0.0

    def thrusts(
        self,
        command: tuple[float, float, float, float],
        position: tuple[float, float, float],
        quat: tuple[float, float, float, float],
        velocity: tuple[float, float, float],
        body_rate: tuple[float, float, float],
    ) -> tuple[float, float, float, float]:
        """Rotor thrusts (N) for a (vx, vy, vz, yaw rate) command, in rotor order fl, fr, rl, rr."""
        p, dt = self.params, self.dt
        ref_p, ref_v = self.ref_position, self.ref_velocity

        # Reference shaping: acceleration-limited velocity, integrated to a position.
        accel_ff = [0.0, 0.0, 0.0]
        inv_tau, leash = self._inv_tau, p.leash
        for axis, limit in enumerate(self._accel_limits):
            # First-order approach, acceleration-limited: the feed-forward acceleration
            # fades out smoothly instead of stepping to zero, so the attitude lag does not
            # turn into velocity overshoot.
            accel = _clamp((command[axis] - ref_v[axis]) * inv_tau, -limit, limit)
            accel_ff[axis] = accel
            ref_v[axis] += accel * dt
            # Leash: never let the reference run away from a blocked vehicle.
            ref_p[axis] = _clamp(
                ref_p[axis] + ref_v[axis] * dt, position[axis] - leash, position[axis] + leash
            )
        self.ref_yaw_rate = _slew(self.ref_yaw_rate, command[3], p.max_yaw_accel * dt)

        qw, qx, qy, qz = quat
        yaw = yaw_of(qw, qx, qy, qz)
        self.ref_yaw = wrap_angle(self.ref_yaw + self.ref_yaw_rate * dt)
        yaw_error = _clamp(wrap_angle(self.ref_yaw - yaw), -p.yaw_leash, p.yaw_leash)
        self.ref_yaw = wrap_angle(yaw + yaw_error)

        # Desired acceleration from position and velocity errors plus the feed-forward.
        kp, kv = p.position_gain, p.velocity_gain
        ax = accel_ff[0] + kv * (ref_v[0] + kp * (ref_p[0] - position[0]) - velocity[0])
        ay = accel_ff[1] + kv * (ref_v[1] + kp * (ref_p[1] - position[1]) - velocity[1])
        az = accel_ff[2] + kv * (ref_v[2] + kp * (ref_p[2] - position[2]) - velocity[2])
        az = max(az, -0.8 * GRAVITY)  # never command free fall
        horizontal = math.hypot(ax, ay)
        horizontal_max = (az + GRAVITY) * self._tan_tilt
        if horizontal > horizontal_max:
            scale = horizontal_max / horizontal
            ax, ay = ax * scale, ay * scale
        fx, fy, fz = p.mass * ax, p.mass * ay, p.mass * (az + GRAVITY)

        # Current rotation matrix (body → world) from the quaternion.
        r00 = 1 - 2 * (qy * qy + qz * qz)
        r01 = 2 * (qx * qy - qw * qz)
        r02 = 2 * (qx * qz + qw * qy)
        r10 = 2 * (qx * qy + qw * qz)
        r11 = 1 - 2 * (qx * qx + qz * qz)
        r12 = 2 * (qy * qz - qw * qx)
        r20 = 2 * (qx * qz - qw * qy)
        r21 = 2 * (qy * qz + qw * qx)
        r22 = 1 - 2 * (qx * qx + qy * qy)

        # Desired attitude: body z along the force, heading from the yaw reference.
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        b3x, b3y, b3z = fx / norm, fy / norm, fz / norm
        c1x, c1y = math.cos(self.ref_yaw), math.sin(self.ref_yaw)
        b2x, b2y, b2z = -b3z * c1y, b3z * c1x, b3x * c1y - b3y * c1x  # b3 × c1
        n2 = math.sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
        b2x, b2y, b2z = b2x / n2, b2y / n2, b2z / n2
        b1x, b1y, b1z = b2y * b3z - b2z * b3y, b2z * b3x - b2x * b3z, b2x * b3y - b2y * b3x

        collective = fx * r02 + fy * r12 + fz * r22  # force projected on the current body z

        # Attitude error e_R = 0.5 vee(Rd^T R - R^T Rd), with Rd = [b1 b2 b3] as columns.
        m01 = b1x * r01 + b1y * r11 + b1z * r21  # (Rd^T R)[0][1]
        m02 = b1x * r02 + b1y * r12 + b1z * r22
        m10 = b2x * r00 + b2y * r10 + b2z * r20
        m12 = b2x * r02 + b2y * r12 + b2z * r22
        m20 = b3x * r00 + b3y * r10 + b3z * r20
        m21 = b3x * r01 + b3y * r11 + b3z * r21
        ex, ey, ez = 0.5 * (m21 - m12), 0.5 * (m02 - m20), 0.5 * (m10 - m01)

        # Desired body rate: the commanded yaw rate about world z, seen in the body frame.
        yr = self.ref_yaw_rate
        wx, wy, wz = body_rate
        wx_err, wy_err, wz_err = wx - r20 * yr, wy - r21 * yr, wz - r22 * yr
        jx, jy, jz = p.inertia
        (krx, kry, krz), (kwx, kwy, kwz) = self._kr, self._kw
        tx = jx * (-krx * ex - kwx * wx_err)
        ty = jy * (-kry * ey - kwy * wy_err)
        tz = jz * (-krz * ez - kwz * wz_err)
        return self.mix(collective, tx, ty, tz)

    def mix(self, collective: float, tx: float, ty: float, tz: float) -> tuple[float, ...]:
        """X-frame mixing, rotor order fl, fr, rl, rr, saturating to [0, max thrust]."""
        p = self.params
        fmax = p.max_rotor_thrust
        quarter = 0.25 * collective
        roll = 0.25 * tx / p.arm_offset
        pitch = 0.25 * ty / p.arm_offset
        yaw = 0.25 * tz / p.yaw_coefficient
        f0, f1 = quarter + roll - pitch, quarter - roll - pitch
        f2, f3 = quarter + roll + pitch, quarter - roll + pitch
        # Keep roll/pitch differences: shift the collective into range first.
        high, low = max(f0, f1, f2, f3), min(f0, f1, f2, f3)
        shift = fmax - high if high > fmax else -low if low < 0.0 else 0.0
        f0, f1, f2, f3 = f0 + shift, f1 + shift, f2 + shift, f3 + shift
        # Then give up as much yaw as needed to keep every rotor in range.
        scale = 1.0
        for f, y in ((f0, -yaw), (f1, yaw), (f2, yaw), (f3, -yaw)):
            if y > 0.0 and f + y > fmax:
                scale = min(scale, max(0.0, fmax - f) / y)
            elif y < 0.0 and f + y < 0.0:
                scale = min(scale, max(0.0, f) / -y)
        yaw *= scale
        return (
            _clamp(f0 - yaw, 0.0, fmax),
            _clamp(f1 + yaw, 0.0, fmax),
            _clamp(f2 + yaw, 0.0, fmax),
            _clamp(f3 - yaw, 0.0, fmax),
        )


@dataclass(frozen=True)
class RoverParams:
    """Geometry and limits of the differential-drive rover."""

    wheel_radius: float = 0.08  # m, matches assets/rover
    track_width: float = 0.36  # m, wheel centre to wheel centre
    max_speed: float = 1.0  # m/s
    max_turn_rate: float = 1.0  # rad/s
    max_accel: float = 1.5  # m/s^2
    max_turn_accel: float = 5.0  # rad/s^2
    max_wheel_speed: float = 16.0  # rad/s


class RoverDriveController:
    """(v, ω) → wheel speeds, with speed, turn-rate and acceleration limits."""

    def __init__(self, params: RoverParams, dt: float) -> None:
        self.params = params
        self.dt = dt
        self.reset()

    def reset(self) -> None:
        self.speed = 0.0
        self.turn_rate = 0.0

    def wheel_speeds(self, speed: float, turn_rate: float) -> tuple[float, float]:
        """Wheel angular speeds (rad/s), left and right, for a commanded (v, ω)."""
        p = self.params
        speed = _clamp(speed, -p.max_speed, p.max_speed)
        turn_rate = _clamp(turn_rate, -p.max_turn_rate, p.max_turn_rate)
        self.speed = _slew(self.speed, speed, p.max_accel * self.dt)
        self.turn_rate = _slew(self.turn_rate, turn_rate, p.max_turn_accel * self.dt)
        half_track = 0.5 * p.track_width
        left = (self.speed - self.turn_rate * half_track) / p.wheel_radius
        right = (self.speed + self.turn_rate * half_track) / p.wheel_radius
        # Scale both together so the path's curvature survives wheel-speed saturation.
        largest = max(abs(left), abs(right))
        if largest > p.max_wheel_speed:
            scale = p.max_wheel_speed / largest
            left, right = left * scale, right * scale
        return left, right
