"""glenosim bench (being written)."""


def add_arguments(parser):
    """Command-line arguments of `glenosim bench`."""


def main(args) -> int:
    raise SystemExit("glenosim bench: not available yet")
