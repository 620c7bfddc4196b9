"""The delay-injecting relay."""
