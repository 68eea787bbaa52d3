"""The C sources of the exported controller (:func:`inclpv.export_c`) and of the compiled
plant (:func:`inclpv.compile_loop`): the fixed parts as files of this folder, the parts that
depend on the design generated around them."""

from functools import cache
from importlib.resources import files
from string import Template

__all__ = ["fill", "source"]


@cache
def source(name: str) -> str:
    """The text of the C file ``name`` of this folder (e.g. ``"helpers.c"``)."""
    return files(__name__).joinpath(name).read_text()


def fill(name: str, **values: object) -> str:
    """The C file ``name`` with its ``${key}`` placeholders replaced by ``values``."""
    return Template(source(name)).substitute(values)
