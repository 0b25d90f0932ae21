"""Errors for bad input: each names where (file, key path or row), what was expected and what was found."""


class InputError(ValueError):
    """Bad user input (model file, motion file, settings).

    ``where`` is the file (and key path, column or line) at fault; ``expected`` and ``found`` say what was
    wanted and what was there.  The message reads ``<where>: expected <expected>, found <found>``.
    """

    def __init__(self, where: str, expected: str, found: str):
        self.where = where
        self.expected = expected
        self.found = found
        super().__init__(f"{where}: expected {expected}, found {found}")


class ModelFileError(InputError):
    """A model file that does not load: unknown or missing keys, wrong types, shapes or values."""


class MotionFileError(InputError):
    """A motion file (.mot, .sto, .csv) that cannot drive a simulation."""
