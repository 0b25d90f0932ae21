"""glenosim.dynamics."""
