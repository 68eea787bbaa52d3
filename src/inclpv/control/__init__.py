"""Realized controllers: the standard, incremental and velocity-form controllers of a
synthesized LPV controller (Section IV-D), the same controllers sampled on a computer, and
their export as C code."""
