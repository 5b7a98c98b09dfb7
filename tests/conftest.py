"""Test configuration: choose the off-screen GL backend before anything imports mujoco."""

from sim import gl

gl.configure()
