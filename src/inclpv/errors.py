"""The errors that mean "the input is wrong" or "the numbers do not hold", reported as
one message without traceback."""

from .analysis import AnalysisError
from .artifacts import ArtifactError
from .config import ConfigError
from .embedding import EmbeddingError
from .expressions import ExpressionError
from .observer import ObserverError
from .synthesis import SynthesisError
from .systems import PlantError

USER_ERRORS = (ConfigError, ExpressionError, PlantError, EmbeddingError, ArtifactError, SynthesisError,
               AnalysisError, ObserverError)
