"""State/Relation features, Context CNN and the graph edges."""

from __future__ import annotations

import math

import pytest
import torch

from wagdat.config import FeatureConfig
from wagdat.nn.features import ContextCNN, FeatureExtractor, agent_frame_states, conv_as_matrix_index, pair_relations


def test_pair_relations_in_i_frame_and_asymmetric() -> None:
    # i at the origin heading north at 2 m/s, j 5 m north of it heading east at 3 m/s.
    s_i = torch.tensor([0.0, 0.0, math.pi / 2, 2.0])
    s_j = torch.tensor([0.0, 5.0, 0.0, 3.0])
    r_ij = pair_relations(s_i, s_j, "cartesian", 10.0, 1.0)
    # j is 0.5 (x 10 m) straight ahead of i; relative heading -pi/2; j's velocity in i's frame (0, -3) minus (2, 0).
    torch.testing.assert_close(r_ij, torch.tensor([0.5, 0.0, 0.0, -1.0, -2.0, -3.0]), atol=1e-6, rtol=0)
    r_ji = pair_relations(s_j, s_i, "cartesian", 10.0, 1.0)
    # From j (heading east), i is 5 m to its right: (0, -0.5).
    torch.testing.assert_close(r_ji[:2], torch.tensor([0.0, -0.5]), atol=1e-6, rtol=0)
    polar = pair_relations(s_i, s_j, "polar", 10.0, 1.0)
    torch.testing.assert_close(polar[:3], torch.tensor([0.5, 1.0, 0.0]), atol=1e-6, rtol=0)


def test_agent_frame_states_origin_and_heading() -> None:
    states = torch.tensor([[[[1.0, 1.0, math.pi / 2, 4.0], [1.0, 3.0, math.pi / 2, 4.0]]]])  # [1, 1, 2, 4]
    mask = torch.tensor([[[True, True]]])
    feats = agent_frame_states(states, mask, states[:, :, -1, :2], states[:, :, -1, 2], 2.0, 4.0)
    # The earlier step lies 2 m behind: (-1, 0) after scaling; velocity along +x; cos 1, sin 0.
    torch.testing.assert_close(feats[0, 0, 0], torch.tensor([-1.0, 0.0, 1.0, 0.0, 1.0, 0.0]), atol=1e-6, rtol=0)
    torch.testing.assert_close(feats[0, 0, 1], torch.tensor([0.0, 0.0, 1.0, 0.0, 1.0, 0.0]), atol=1e-6, rtol=0)


def test_context_cnn_shapes() -> None:
    cnn = ContextCNN(16, (8, 8, 16, 16, 16), (2, 1, 2, 1, 1), 5, 32)
    assert cnn(torch.randn(7, 3, 16, 16)).shape == (7, 32)
    assert cnn(torch.randn(0, 3, 16, 16)).shape == (0, 32)
    assert len(cnn.convs) == 10  # 5 conv layers + activations


@pytest.mark.parametrize(
    ("patch", "channels", "strides", "first_dense"),
    [
        (16, (8, 16, 16, 16, 16), (2, 2, 2, 1, 1), 1),  # the default: layers 2-5 as matrices
        (16, (8, 8, 16, 16, 16), (2, 1, 2, 1, 1), 1),  # a matrix of exactly DENSE_CONV_MAX entries
        (8, (8, 16, 16, 16, 16), (2, 2, 2, 1, 1), 0),  # every layer
        (32, (8, 16, 16, 16, 16), (2, 2, 2, 1, 1), 2),
    ],
)
def test_context_cnn_dense_layers_equal_the_convolutions(patch, channels, strides, first_dense) -> None:
    torch.manual_seed(0)
    cnn = ContextCNN(patch, channels, strides, 5, 32)
    assert cnn.first_dense == first_dense
    x = torch.randn(9, 3, patch, patch)
    h = x
    for layer in cnn.convs:  # the plain Conv2d / LeakyReLU stack the state dict describes
        h = layer(h)
    reference = cnn.head(h.flatten(1))
    out = cnn(x)
    torch.testing.assert_close(out, reference, atol=1e-6, rtol=1e-5)
    params = list(cnn.parameters())
    grads = torch.autograd.grad(out.square().sum(), params)
    reference_grads = torch.autograd.grad(reference.square().sum(), params)
    for g, r in zip(grads, reference_grads, strict=True):
        torch.testing.assert_close(g, r, atol=1e-5, rtol=1e-4)


def test_conv_as_matrix_index_maps_taps_and_padding() -> None:
    # One channel, 3 x 3 input, 3 x 3 kernel, stride 1, padding 1: output (0, 0) sees input (0, 0) through the
    # kernel's centre tap (1, 1) and input (2, 2) not at all.
    index = conv_as_matrix_index(1, 1, 3, 3, 1, 1)
    assert index.shape == (9, 9)
    assert index[0, 0] == 1 * 3 + 1
    assert index[1, 0] == 1 * 3 + 2  # input (0, 1) is one tap to the right of output (0, 0)
    assert index[8, 0] == 9  # the appended zero


def test_edges_threshold_self_loops_and_masks() -> None:
    fe = FeatureExtractor(FeatureConfig(), node_dim=16, edge_threshold_m=10.0, use_context=False)
    # One scene, 3 agents, 1 step: agents 0 and 1 are 6 m apart, agent 2 is 20 m away; agent 1 is masked later.
    states = torch.tensor([[[[0.0, 0.0, 0.0, 1.0]], [[6.0, 0.0, 0.0, 1.0]], [[20.0, 0.0, 0.0, 1.0]]]])
    mask = torch.ones(1, 3, 1, dtype=torch.bool)
    edge_sq, adj = fe.edges(states, mask)
    expected = torch.tensor([[[1, 1, 0], [1, 1, 0], [0, 0, 1]]], dtype=torch.bool)
    assert torch.equal(adj, expected)
    assert bool((edge_sq[~adj] == 0).all()) and bool((edge_sq[adj] > 0).all())
    mask[0, 1, 0] = False
    _, adj = fe.edges(states, mask)
    assert torch.equal(adj, torch.tensor([[[1, 0, 0], [0, 0, 0], [0, 0, 1]]], dtype=torch.bool))


def test_nodes_use_no_context_embedding_where_invalid() -> None:
    torch.manual_seed(4)
    fe = FeatureExtractor(FeatureConfig(), node_dim=16, edge_threshold_m=10.0, use_context=True)
    with torch.no_grad():
        fe.no_context.normal_()
    states = torch.randn(2, 2, 3, 4)
    mask = torch.ones(2, 2, 3, dtype=torch.bool)
    origin, yaw = states[:, :, -1, :2], states[:, :, -1, 2]
    patches = torch.rand(2, 2, 3, 3, 16, 16)
    valid = torch.tensor([True, False])
    out = fe.nodes(states, mask, origin, yaw, patches, valid)
    # Scene 1 has no map: its nodes must not depend on its patches.
    out2 = fe.nodes(states, mask, origin, yaw, patches.clone().index_fill_(0, torch.tensor([1]), 5.0), valid)
    torch.testing.assert_close(out[1], out2[1])
    assert not torch.allclose(out[0], fe.nodes(states, mask, origin, yaw, patches * 2, valid)[0])
    # Equal to passing no patches at all.
    torch.testing.assert_close(out[1], fe.nodes(states, mask, origin, yaw, None, None)[1])
