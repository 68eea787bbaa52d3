"""The errors that mean "the input is wrong", reported as one message without traceback."""

from .artifacts import ArtifactError
from .config import ConfigError
from .embedding import EmbeddingError
from .expressions import ExpressionError
from .systems import PlantError

USER_ERRORS = (ConfigError, ExpressionError, PlantError, EmbeddingError, ArtifactError)
