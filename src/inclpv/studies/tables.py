"""The table of a study's result: one row per entry (each entry's ``row()``)."""

from __future__ import annotations

__all__ = ["frame_of"]


def frame_of(entries):
    """A pandas ``DataFrame`` with one row per entry, from each entry's ``row()`` dict.

    Parameters
    ----------
    entries : iterable
        The study's designs or comparisons (objects with a ``row()`` method).

    Returns
    -------
    pandas.DataFrame

    Examples
    --------
    >>> class Entry:
    ...     def __init__(self, gamma): self.gamma = gamma
    ...     def row(self): return {"gamma": self.gamma}
    >>> frame_of([Entry(1.2), Entry(0.9)]).gamma.tolist()
    [1.2, 0.9]
    """
    import pandas as pd

    return pd.DataFrame([entry.row() for entry in entries])
