"""Wrappers over the navigation environments (the single-robot Gymnasium view)."""

from mrlsp_env.wrappers.single_robot import SingleRobotEnv

__all__ = ["SingleRobotEnv"]
