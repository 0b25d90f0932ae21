"""glenosim.results."""
