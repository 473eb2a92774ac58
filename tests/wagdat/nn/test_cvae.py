"""KL and MMD against hand-computed values."""

from __future__ import annotations

import math

import torch

from wagdat.nn.cvae import GaussianHead, kernel_matrix, kl_diag_gaussians, mmd, reparameterize


def test_kl_hand_values() -> None:
    # KL(N(1, 1) || N(0, 1)) = 0.5 * 1^2 = 0.5 per dimension.
    kl = kl_diag_gaussians(torch.ones(1, 3), torch.zeros(1, 3), torch.zeros(1, 3), torch.zeros(1, 3))
    torch.testing.assert_close(kl, torch.tensor([1.5]))
    # KL(N(0, 1) || N(0, e^2)) = 0.5 * (2 - 0 + e^-2 - 1).
    kl = kl_diag_gaussians(torch.zeros(1), torch.zeros(1), torch.zeros(1), torch.full((1,), 2.0))
    torch.testing.assert_close(kl, torch.tensor(0.5 * (1 + math.exp(-2))))
    # Identical distributions: 0.
    m, lv = torch.randn(4, 5), torch.randn(4, 5)
    torch.testing.assert_close(kl_diag_gaussians(m, lv, m, lv), torch.zeros(4))


def test_kernels_hand_values() -> None:
    x, y = torch.tensor([[0.0]]), torch.tensor([[1.0]])
    # Z = 1, bandwidth 1: c = 2.
    torch.testing.assert_close(kernel_matrix(x, y, "rbf"), torch.tensor([[math.exp(-0.5)]]))
    torch.testing.assert_close(kernel_matrix(x, y, "imq"), torch.tensor([[2 / 3]]))
    torch.testing.assert_close(mmd(x, y, "rbf"), torch.tensor(2 - 2 * math.exp(-0.5)))
    torch.testing.assert_close(mmd(x, y, "imq"), torch.tensor(2 - 4 / 3))


def test_mmd_properties() -> None:
    torch.manual_seed(3)
    a = torch.randn(64, 8)
    torch.testing.assert_close(mmd(a, a), torch.tensor(0.0), atol=1e-6, rtol=0)
    near, far = mmd(a, torch.randn(64, 8)), mmd(a, torch.randn(64, 8) + 3.0)
    assert 0 <= near < far


def test_gaussian_head_and_reparameterize() -> None:
    head = GaussianHead(10, latent_dim=4, hidden=16)
    mean, logvar = head(torch.randn(7, 10))
    assert mean.shape == logvar.shape == (7, 4)
    z = reparameterize(torch.ones(2, 1, 3), torch.full((2, 1, 3), math.log(4.0)), torch.ones(2, 5, 3))
    torch.testing.assert_close(z, torch.full((2, 5, 3), 3.0))
