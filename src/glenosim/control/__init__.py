"""glenosim.control."""
