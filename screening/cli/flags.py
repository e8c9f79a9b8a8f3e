"""Flags for parameter names: the library's :class:`~screening.errors.ParameterError`
names the parameter (``n``, ``out``), a command's message names the flag the user
typed (``--n``, ``--out``).

A command maps the errors of the library calls it makes with the user's arguments
(:func:`as_flags`); the errors of deeper work (a packing inside a sweep task) keep the
names of their own parameters.
"""

from __future__ import annotations

from contextlib import contextmanager

from screening.errors import ParameterError

__all__ = ["COMMON", "flag_of", "as_flags", "error_text"]

# the run folder of every command that writes one (screening.runfolder)
COMMON = {"out": "--out"}


def flag_of(name: str, flags: dict[str, str]) -> str:
    """The flag of parameter ``name`` (``flags``, then :data:`COMMON`), or ``name``."""
    return flags.get(name, COMMON.get(name, name))


@contextmanager
def as_flags(flags: dict[str, str]):
    """Re-raise a :class:`ParameterError` of the body with its parameter's flag as the
    name (the message unchanged); an error on another parameter passes as it is."""
    try:
        yield
    except ParameterError as exc:
        flag = flag_of(exc.name, flags)
        if flag == exc.name:
            raise
        raise ParameterError(flag, exc.message) from exc


def error_text(exc: ParameterError) -> str:
    """``exc`` as a command prints it: ``<flag or name>: <message>``."""
    flag = flag_of(exc.name, {})
    return str(exc) if flag == exc.name else f"{flag}: {exc.message}"
