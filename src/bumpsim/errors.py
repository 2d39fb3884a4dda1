"""Exceptions raised by bumpsim.

Every refusal of user input (files, options, TOML keys, out-of-range values) raises
:class:`InputError`. It subclasses :class:`ValueError`, so library users can catch either; the
command line turns it into one line on stderr and exit status 2.
"""


class InputError(ValueError):
    """Bad user input: a malformed file, an unknown name, an out-of-range value."""


def shown(value) -> str:
    """A value as an error message quotes it: TOML's ``true`` / ``false`` for booleans (as the
    user wrote them in a study or vehicle file), Python's ``repr`` otherwise."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)
