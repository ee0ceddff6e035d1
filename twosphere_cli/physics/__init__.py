"""The physics of the two-sphere swimmer: the models (Sec. II, :mod:`.models`), their
Fourier moments (Secs. III-IV, :mod:`.moments`), the single-sphere streaming
(:mod:`.streaming`) and the extension model (:mod:`.extension`).

The imports run one way, ``moments <- models <- extension``.  Importing the package
registers the extension model ``oseen-dipole-streaming`` after the paper's three models, so
:data:`.models.MODELS` holds all four however it is reached.
"""

from . import extension as _extension  # noqa: F401  (registers oseen-dipole-streaming)
