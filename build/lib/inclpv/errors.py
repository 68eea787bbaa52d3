"""The base of every error that means "the input is wrong" or "the numbers do not hold";
the command line reports such errors as one message, without a traceback."""


class InclpvError(Exception):
    """Base class of the errors inclpv reports to the user."""
