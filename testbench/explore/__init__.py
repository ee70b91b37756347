"""Design-space exploration: gates against error, searched and cached per point."""
