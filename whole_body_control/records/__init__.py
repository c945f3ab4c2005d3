"""Recorded runs: rosbag2/MCAP bags written and read without rclpy, the robot's frames added to
bags, the ``controller_state`` layout and ``replay --verify`` (a bag recomputed tick by tick)."""
