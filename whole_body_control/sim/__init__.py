"""Runs without ROS: the kinematic plant, the closed-loop runner with its record and metrics,
the compiled batch, the tracker's sensing model and scenario files."""
