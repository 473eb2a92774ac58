"""Neural network modules of Social-WaGDAT: one module per concept.

- ``features``: State MLP, Relation MLP, Context CNN and the ``FeatureExtractor`` combining them;
- ``attention``: topological (GDAT) and temporal attention;
- ``gdat``: the graph double-attention encoder;
- ``cvae``: posterior/prior heads, KL and MMD;
- ``decoder``: GRU + saturation + bicycle cell, and the displacement decoder;
- ``synthetic``: random ``SceneBatch``es for tests and benchmarks.
"""

from wagdat.nn.attention import TemporalAttention, TopologicalAttention, masked_softmax
from wagdat.nn.cvae import GaussianHead, kernel_matrix, kl_diag_gaussians, mmd
from wagdat.nn.decoder import BicycleDecoder, DisplacementDecoder, saturate
from wagdat.nn.features import ContextCNN, FeatureExtractor, RelationMLP, StateMLP
from wagdat.nn.gdat import GDATEncoder

__all__ = [
    "BicycleDecoder",
    "ContextCNN",
    "DisplacementDecoder",
    "FeatureExtractor",
    "GDATEncoder",
    "GaussianHead",
    "RelationMLP",
    "StateMLP",
    "TemporalAttention",
    "TopologicalAttention",
    "kernel_matrix",
    "kl_diag_gaussians",
    "masked_softmax",
    "mmd",
    "saturate",
]
