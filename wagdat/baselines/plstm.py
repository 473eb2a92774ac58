"""P-LSTM (``p-lstm``): a per-agent LSTM encoder-decoder with a noise input, no interaction.

What is implemented: ``wagdat.baselines.seq2seq.NoisySeq2Seq`` with no interaction hooks, i.e. the "vanilla
LSTM" of Social-GAN's comparisons made stochastic by a Gaussian noise vector fed to the decoder's initial state
and trained with the variety (best-of-K) loss.
"""

from __future__ import annotations

from wagdat.baselines.seq2seq import NoisySeq2Seq, Seq2SeqConfig
from wagdat.registry import register_model


@register_model("p-lstm")
class PLSTM(NoisySeq2Seq):
    """LSTM encoder-decoder with noise (see the module docstring)."""

    registry_name = "p-lstm"
    config_cls = Seq2SeqConfig
