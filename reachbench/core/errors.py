"""Errors the CLI turns into one-line messages instead of tracebacks."""


class ReachbenchError(Exception):
    """A problem with what the user asked for (bad input, unknown name, missing file)."""


class BudgetExhausted(Exception):
    """Raised by the real-step recorder when an algorithm steps past its budget.

    Algorithms that loop "until told to stop" may rely on it; the harness treats it as
    the normal end of training.
    """
