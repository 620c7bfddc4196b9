"""Bring-up of the teleoperation graph: launcher, in-process runner, collector."""
