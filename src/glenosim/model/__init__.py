"""glenosim.model."""
