"""Logs: the robot's own flight logs read into the bench, and the bench's trials written out as logs."""
