"""Robot logs: reading PX4 ULog, ROS bags and CSV, mapping them onto the bench channels, finding events."""
