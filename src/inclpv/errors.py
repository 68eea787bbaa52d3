"""The base of every error that means "the input is wrong" or "the numbers do not hold";
the command line reports such errors as one message, without a traceback."""


class InclpvError(Exception):
    """Base class of the errors inclpv reports to the user.

    Every failure a user can cause (a wrong config key, an infeasible LMI, a solver
    failure, a missing or mismatched artifact) raises a subclass with one message that
    names the cause; catch this class to handle them all.

    Parameters
    ----------
    message : str
        What is wrong, in one line.

    Examples
    --------
    >>> import inclpv
    >>> try:
    ...     inclpv.load_system("no/such/system.yaml")
    ... except inclpv.InclpvError as error:
    ...     print(type(error).__name__, "-", error)
    ConfigError - no/such/system.yaml: file not found
    """

    def __init__(self, message: str):
        super().__init__(message)


class ConfigError(InclpvError, ValueError):
    """A configuration file is missing, malformed, or semantically wrong.

    Parameters
    ----------
    message : str
        One line naming the file and the key, and what is wrong there.

    Examples
    --------
    >>> import inclpv
    >>> inclpv.load_system("config/systems/nothing.yaml")
    Traceback (most recent call last):
    ...
    inclpv.errors.ConfigError: config/systems/nothing.yaml: file not found
    """

