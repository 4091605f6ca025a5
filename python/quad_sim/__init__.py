"""The quad family from Python: model, sensors, identification, estimators, controller,
simulator and replay of the Parrot AR.Drone of Yue Sun's 2012 thesis, running the Rust crates.

SI units inside (m, s, rad, N), except where a name carries its unit (``accel_g``,
``motor_pwm``). Body frame x forward, y left, z up; ZYX Euler angles [roll, pitch, yaw]. Every
Rust error is raised as a ``QuadError`` (a ``ValueError``) subclass with the Rust message.
"""

from ._native import *  # noqa: F401,F403
from ._native import __version__  # noqa: F401
