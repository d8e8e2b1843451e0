"""Errors raised for bad user input (config, command line, files)."""


class FowtInputError(ValueError):
    """Bad input, reported as one line naming the input, the value and what is allowed."""


def require(condition: bool, message: str) -> None:
    """Raise :class:`FowtInputError` with ``message`` unless ``condition`` holds."""
    if not condition:
        raise FowtInputError(message)
