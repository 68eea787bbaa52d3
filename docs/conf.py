"""Sphinx configuration of the inclpv documentation (``make docs`` writes build/docs/index.html).

The pages are Markdown (MyST) organised as tutorial, how-to guides, explanation and
reference; the API reference comes from the docstrings (autodoc with numpydoc, which
validates them: a public function or class without its Parameters, Returns or Examples
section is a warning, and ``make docs`` runs with ``-W``). The configuration reference, the
command line and the results page are generated when the build starts (``_ext/inclpv_docs.py``).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "inclpv"
author = "the inclpv developers"
copyright = "the inclpv developers; MIT License"
extensions = ["sphinx.ext.autodoc", "numpydoc", "myst_parser", "inclpv_docs"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_generated"]
myst_enable_extensions = ["colon_fence"]
myst_heading_anchors = 3
html_theme = "pydata_sphinx_theme"  # the theme of NumPy, SciPy and pandas
html_title = "inclpv"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 6,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": [],
}
html_sidebars = {"index": [], "results": [], "benchmarks": []}
html_static_path = ["_static"]
html_css_files = ["inclpv.css"]
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the numpydoc sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
# Every public function and class: documented, all parameters described (and no unknown
# ones), a Returns section for functions, an Examples section.
numpydoc_validation_checks = {"GL08", "PR01", "PR02", "RT01", "EX01"}
# Methods and attributes of the classes are documented, but validated only as part of their class.
# A typing.Protocol's signature is the (*args, **kwargs) of Protocol itself: its attributes
# are documented instead.
numpydoc_validation_exclude = {r"\.[A-Z]\w*\.\w+$", r"^inclpv\.Controller$"}
