"""Sphinx configuration of the inclpv API reference (``make docs`` writes build/docs/index.html).

numpydoc renders the docstrings and validates them: a public function or class without its
Parameters, Returns or Examples section is a warning, and ``make docs`` (``-W``) fails on it.
"""

project = "inclpv"
author = "the inclpv developers"
extensions = ["sphinx.ext.autodoc", "numpydoc"]
exclude_patterns = ["_build"]
html_theme = "alabaster"
autodoc_member_order = "bysource"
autodoc_typehints = "none"          # the numpydoc sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
# Every public function and class: documented, all parameters described (and no unknown
# ones), a Returns section for functions, an Examples section.
numpydoc_validation_checks = {"GL08", "PR01", "PR02", "RT01", "EX01"}
# Methods and attributes of the classes are documented, but validated only as part of their class.
numpydoc_validation_exclude = {r"\.[A-Z]\w*\.\w+$"}
