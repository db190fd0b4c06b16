"""The exceptions vgc raises. Bad input always names the file (or argument) and the field."""


class VgcError(Exception):
    """Base class of every error vgc raises on purpose."""


class InvalidInputError(VgcError, ValueError):
    """A malformed or inconsistent input: `source` is the file or argument, `field` the element."""

    def __init__(self, message: str, source: str = "", field: str = ""):
        super().__init__(message)
        self.source = source
        self.field = field


def invalid(source, field: str, problem: str) -> InvalidInputError:
    """An InvalidInputError whose message reads 'source: field: problem'."""
    return InvalidInputError(f"{source}: {field}: {problem}", str(source), field)
