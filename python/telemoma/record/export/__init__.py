"""Exporting recorded episodes as imitation-learning datasets (robomimic HDF5, LeRobot v3)."""
