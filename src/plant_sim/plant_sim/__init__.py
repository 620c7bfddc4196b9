"""Simulated master and slave arms."""
