"""glenosim.plotting."""
