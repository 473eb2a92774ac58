"""The generative core: Gaussian posterior and prior over z, and the pure KL and MMD functions."""

from __future__ import annotations

import torch
from torch import Tensor, nn

from wagdat.nn.features import mlp

# Log-variances are clamped to this range: exp() of an unbounded head overflows early in training.
_LOGVAR_MIN, _LOGVAR_MAX = -10.0, 6.0


class GaussianHead(nn.Module):
    """An MLP giving a diagonal Gaussian: ``x [M, in_dim] -> (mean [M, z], logvar [M, z])``.

    The posterior ``q(z | x, y)`` reads ``[v_h || v_f]``; the history-conditioned prior ``p(z | y)`` reads ``v_h``.
    """

    def __init__(self, in_dim: int, latent_dim: int = 32, hidden: int = 128, layers: int = 3, negative_slope=0.2):
        super().__init__()
        self.in_dim, self.latent_dim = in_dim, latent_dim
        self.net = mlp(in_dim, hidden, 2 * latent_dim, layers, negative_slope)

    def forward(self, x: Tensor) -> tuple[Tensor, Tensor]:
        mean, logvar = self.net(x).chunk(2, dim=-1)
        return mean, logvar.clamp(_LOGVAR_MIN, _LOGVAR_MAX)


class MixtureHead(nn.Module):
    """An MLP giving a mixture of diagonal Gaussians: ``x [M, in_dim] -> (means [M, C, z], logvars [M, C, z],
    logits [M, C])``, the history-conditioned prior of ``latent.prior = "modes"``."""

    def __init__(
        self, in_dim: int, latent_dim: int = 32, modes: int = 20, hidden: int = 128, layers: int = 3, negative_slope=0.2
    ):
        super().__init__()
        self.in_dim, self.latent_dim, self.modes = in_dim, latent_dim, modes
        self.net = mlp(in_dim, hidden, modes * (2 * latent_dim + 1), layers, negative_slope)

    def forward(self, x: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        out = self.net(x)
        c, z = self.modes, self.latent_dim
        logits = out[..., :c]
        mean, logvar = out[..., c:].unflatten(-1, (c, 2 * z)).chunk(2, dim=-1)
        return mean, logvar.clamp(_LOGVAR_MIN, _LOGVAR_MAX), logits


def kl_diag_gaussians(mean_q: Tensor, logvar_q: Tensor, mean_p: Tensor, logvar_p: Tensor) -> Tensor:
    """KL(q || p) of diagonal Gaussians, summed over the last axis.

    ``0.5 * sum(logvar_p - logvar_q + (exp(logvar_q) + (mean_q - mean_p)^2) / exp(logvar_p) - 1)``

    Args:
        mean_q, logvar_q, mean_p, logvar_p: [..., Z] (broadcastable).

    Returns:
        [...] nats.
    """
    return 0.5 * (logvar_p - logvar_q + (logvar_q.exp() + (mean_q - mean_p) ** 2) / logvar_p.exp() - 1).sum(-1)


def kernel_matrix(x: Tensor, y: Tensor, kernel: str = "imq", bandwidth: float = 1.0) -> Tensor:
    """``k(x_i, y_j)`` for ``x [M, Z]``, ``y [L, Z]`` -> ``[M, L]``.

    With ``c = 2 * Z * bandwidth`` (the Wasserstein auto-encoder's choice for a unit prior):
    RBF ``exp(-|x - y|^2 / c)``, IMQ ``c / (c + |x - y|^2)``.
    """
    c = 2.0 * x.shape[-1] * bandwidth
    # |x - y|^2 = |x|^2 + |y|^2 - 2 x.y: a matrix product instead of an [M, L, Z] difference tensor.
    d2 = ((x * x).sum(-1)[:, None] + (y * y).sum(-1)[None, :] - 2 * x @ y.T).clamp_min(0)
    if kernel == "rbf":
        return torch.exp(-d2 / c)
    if kernel == "imq":
        return c / (c + d2)
    raise ValueError(f"unknown kernel {kernel!r} (expected 'rbf' or 'imq')")


def mmd(x: Tensor, y: Tensor, kernel: str = "imq", bandwidth: float = 1.0) -> Tensor:
    """Squared maximum mean discrepancy between the samples ``x [M, Z]`` and ``y [L, Z]`` (biased V-statistic).

    ``mean k(x, x') + mean k(y, y') - 2 mean k(x, y)``: >= 0, and 0 when the two sample sets are equal.
    """
    return (
        kernel_matrix(x, x, kernel, bandwidth).mean()
        + kernel_matrix(y, y, kernel, bandwidth).mean()
        - 2 * kernel_matrix(x, y, kernel, bandwidth).mean()
    )


def reparameterize(mean: Tensor, logvar: Tensor, noise: Tensor) -> Tensor:
    """``mean + exp(logvar / 2) * noise``; ``noise`` broadcasts against ``mean`` (e.g. [M, K, Z] vs [M, 1, Z])."""
    return mean + torch.exp(0.5 * logvar) * noise
