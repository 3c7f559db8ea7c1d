"""ROS 2 room: the only part of the package that imports rclpy and message packages."""
