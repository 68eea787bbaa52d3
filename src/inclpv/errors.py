"""The errors inclpv reports: one base class and one subclass for each thing a user can act
on. The command line reports each as one message, without a traceback.

=====================  ==========================================================  =================
class                  what happened                                               what to change
=====================  ==========================================================  =================
:class:`ConfigError`   a file, key, plant, expression, name or option is wrong     the input
:class:`InfeasibleError` the LMIs have no solution                                 the weights or P
:class:`SolverError`   the solver failed, or its answer does not check             scaling, settings
:class:`SimulationError` a closed loop cannot be built or simulated as asked       the scenario
:class:`ExportError`   a controller or expression the C export does not cover      the controller
:class:`ArtifactError` an artifact is missing, corrupted or of another version     rerun its stage
=====================  ==========================================================  =================
"""

__all__ = [
    "InclpvError",
    "ConfigError",
    "SolverError",
    "InfeasibleError",
    "SimulationError",
    "ExportError",
    "ArtifactError",
]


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
    """The input is wrong: a configuration file is missing, malformed or semantically
    wrong, or a plant, expression, name, region or option given to the library is.

    Parameters
    ----------
    message : str
        One line naming the file and the key (or the argument), and what is wrong there.

    Examples
    --------
    >>> import inclpv
    >>> inclpv.load_system("systems/nothing.yaml")
    Traceback (most recent call last):
    ...
    inclpv.errors.ConfigError: systems/nothing.yaml: file not found
    """


class SolverError(InclpvError, RuntimeError):
    """The solver failed on the LMIs, or its point does not check (a certificate that
    does not hold, a matrix that is not positive definite): the problem may be badly
    conditioned (see the synthesis' ``scaling``) or at the edge of feasibility.

    Parameters
    ----------
    message : str
        The system and kind, and each attempt that failed with its reason.

    Examples
    --------
    >>> import inclpv
    >>> issubclass(inclpv.InfeasibleError, inclpv.SolverError)
    True
    """


class InfeasibleError(SolverError):
    """The LMIs have no solution (the solver's certificate of infeasibility, or a fixed
    mode that no controller can move): a γ below the optimum, a pole region that excludes
    a fixed mode, weights no controller meets.

    Parameters
    ----------
    message : str
        The system and kind, what was asked, and what would make it feasible.

    Examples
    --------
    An LTI plant whose optimum γ is 1 (``z = w`` whatever the controller) asked for 0.5:

    >>> import inclpv
    >>> plant = inclpv.GeneralizedPlant.from_matrices(
    ...     A=[[-1]], Bw=[[0, 0]], Bu=[[1]], Cz=[[0], [0]], Dzw=[[1, 0], [0, 0]], Dzu=[[0], [1]], Cy=[[1]],
    ...     Dyw=[[0, 1]])
    >>> inclpv.synthesize_at(plant, 0.5)
    Traceback (most recent call last):
    ...
    inclpv.errors.InfeasibleError: plant (lpv): ...
    """


class SimulationError(InclpvError, RuntimeError):
    """A closed loop cannot be built or simulated as asked (a controller designed at
    another sampling time, no rest state to measure a gain from, an integrator that fails).

    Parameters
    ----------
    message : str
        The system, the run and what failed.

    Examples
    --------
    >>> import inclpv
    >>> issubclass(inclpv.SimulationError, RuntimeError)
    True
    """


class ExportError(InclpvError, ValueError):
    """A controller the C export does not cover, or an expression without a C form.

    Parameters
    ----------
    message : str
        What the export met, and what it covers.

    Examples
    --------
    >>> import inclpv
    >>> issubclass(inclpv.ExportError, inclpv.InclpvError)
    True
    """


class ArtifactError(InclpvError, RuntimeError):
    """An artifact (a file under ``results/``) is missing, corrupted, or written by an
    incompatible version: rerun the stage that writes it.

    Parameters
    ----------
    message : str
        The artifact's path and what is wrong with it.

    Examples
    --------
    >>> import inclpv
    >>> issubclass(inclpv.ArtifactError, inclpv.InclpvError)
    True
    """
