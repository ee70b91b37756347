"""What a scene does not need, dropped without changing a single output bit."""
