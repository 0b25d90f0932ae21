"""glenosim reproduce (being written)."""


def add_arguments(parser):
    """Command-line arguments of `glenosim reproduce`."""


def main(args) -> int:
    raise SystemExit("glenosim reproduce: not available yet")
