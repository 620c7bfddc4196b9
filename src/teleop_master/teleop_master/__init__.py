"""Master-side controller node."""
