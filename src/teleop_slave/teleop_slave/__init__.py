"""Slave-side controller node."""
