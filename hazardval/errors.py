"""The one exception every user-facing check raises."""


class HazardvalError(ValueError):
    """A bad input or an unusable file, said in one line that names the parameter and what is allowed.

    A subclass of :class:`ValueError`, so ``except ValueError`` keeps working. The command
    line prints these as one line (exit code 2); any other exception is a bug and keeps its
    traceback.
    """
