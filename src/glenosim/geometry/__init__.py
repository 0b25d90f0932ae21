"""glenosim.geometry."""
