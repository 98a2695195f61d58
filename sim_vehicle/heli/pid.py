"""A PID with a clamped integrator and derivative on measurement, stepped with ``dt``."""

from __future__ import annotations


class Pid:
    """``out = kp*err + ki*integral(err) - kd*d(measurement)/dt``; the integrator is clamped."""

    __slots__ = ("i_max", "integral", "kd", "ki", "kp", "prev")

    def __init__(self, kp: float, ki: float = 0.0, kd: float = 0.0, i_max: float = 1.0) -> None:
        self.kp, self.ki, self.kd, self.i_max = kp, ki, kd, i_max
        self.integral = 0.0
        self.prev: float | None = None

    def step(self, err: float, measured: float, dt: float, integrate: bool = True) -> float:
        if integrate and self.ki:
            i = self.integral + self.ki * err * dt
            lim = self.i_max
            self.integral = lim if i > lim else (-lim if i < -lim else i)
        d = 0.0
        if self.kd and self.prev is not None:
            d = -self.kd * (measured - self.prev) / dt
        self.prev = measured
        return self.kp * err + self.integral + d

    def reset(self) -> None:
        self.integral = 0.0
        self.prev = None
