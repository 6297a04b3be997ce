"""Exceptions of seaice. Their messages are the one-line messages of the ``seaice`` CLI (what it
prints after ``error:``): they name the file (or argument), the key, the value and what is
allowed."""


class Error(Exception):
    """Base class of seaice's errors."""


class InputError(Error, ValueError):
    """Bad input: a scene, path or material (file, TOML text or dict), an override or an
    argument that cannot be used."""


class RunError(Error, RuntimeError):
    """A computation that failed: a return mapping that did not converge, a stress target the
    mixed control cannot reach, an MPM step that went wrong (non-finite values, points leaving the
    grid)."""


class Interrupted(KeyboardInterrupt):
    """A run stopped by Ctrl-C (SIGINT): a checkpoint was written; the message says how to
    continue (``seaice.run(resume=DIR)``)."""
