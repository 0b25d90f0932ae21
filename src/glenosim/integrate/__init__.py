"""glenosim.integrate."""
