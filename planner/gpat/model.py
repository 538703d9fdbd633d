"""The General Part Assembly Transformer (PyTorch, CPU or CUDA, no custom extensions).

Shapes: B batch, M target points fed to the PointNet, T target tokens, N parts (padded),
P points per part, H hidden size, K neighbours.

- Target encoder: a per-point PointNet (shared MLP, per-point feature concatenated with the
  max-pooled global feature, projected to H) on the M target points. Tokens are the first T
  target points (the cloud is FPS-ordered, so its prefix is a farthest point sample); each token
  takes the mean feature of its ``pool_neighbours`` nearest input points (the mean is taken
  before the affine projection, which is the same and 4x less work).
- Local shape (``local_shape``, off in the paper's design): each token also max-pools an MLP
  of its pooled points' coordinates relative to it, added to its feature.
- Part encoder: the same PointNet design, max-pooled per part, plus a learned instance slot
  embedding; the slots are a random permutation per forward in training, so identical parts
  can be told apart without the model keying on part order.
- Layers (pre-norm, residual): (1) point self-attention over the k nearest tokens in 3-D
  (neighbour sets computed once per forward with ``torch.cdist`` + ``topk``; a relative
  position encoding MLP(p_i - p_j) as a per-head attention bias) or over all tokens when
  k >= T;
  (2) part self-attention with padding mask; (3) point-to-part and (4) part-to-point
  cross-attention; (5) feed-forward on both. Attention is ``F.scaled_dot_product_attention``.
- Heads: ``gpat`` / ``tf``: logits_{t,i} = <f_T(v_t), f_P(u_i)> / sqrt(H), with f_T and f_P
  two-layer MLPs (Linear, GELU, Linear), padded parts masked (the softmax over parts is taken
  by the loss and at inference). ``reg``: an MLP per part
  regressing a translation and a 6-D rotation (two columns, Gram-Schmidt).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from planner.gpat.config import GPATConfig

LOCAL_SHAPE_WIDTHS = (32, 64)  # the local shape branch's MLP (GPATConfig.local_shape)


def knn_indices(queries: torch.Tensor, points: torch.Tensor, k: int) -> torch.Tensor:
    """(B, Q, k) indices of the k nearest ``points`` (B, S, 3) of each query (B, Q, 3)."""
    return torch.cdist(queries, points).topk(k, dim=-1, largest=False).indices


def gather_rows(values: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """``values`` (B, S, C) gathered at ``index`` (B, Q, K) -> (B, Q, K, C)."""
    b, s, c = values.shape
    # rows of the flattened (B * S, C) values: one index_select, not a gather over an index
    # expanded to every channel (the same copy, about 10x faster on the CPU)
    flat = (index + s * torch.arange(b, device=index.device)[:, None, None]).reshape(-1)
    return values.reshape(b * s, c).index_select(0, flat).reshape(*index.shape, c)


def point_mlp(widths: tuple[int, ...]) -> nn.Sequential:
    """A shared MLP on 3-D points: Linear, LayerNorm and GELU per width."""
    layers: list[nn.Module] = []
    previous = 3
    for width in widths:
        layers += [nn.Linear(previous, width), nn.LayerNorm(width), nn.GELU()]
        previous = width
    return nn.Sequential(*layers)


class PointNet(nn.Module):
    """Shared per-point MLP, max-pooled; ``per_point``: each point's feature concatenated
    with the pooled one, averaged over groups of points (one group per token)."""

    def __init__(self, widths: tuple[int, ...], hidden: int, per_point: bool) -> None:
        super().__init__()
        self.mlp = point_mlp(widths)
        self.per_point = per_point
        self.project = nn.Linear(2 * widths[-1] if per_point else widths[-1], hidden)

    def forward(self, points: torch.Tensor, groups: torch.Tensor | None = None) -> torch.Tensor:
        """``points`` (..., P, 3) -> (..., H); ``per_point``: (B, M, 3) and ``groups``
        (B, T, K) indices of points -> (B, T, H), the mean of W [f_j, g] + b over each group.
        The projection is affine, so it is applied after the mean (to T rows, not M)."""
        features = self.mlp(points)  # (..., P, C)
        pooled = features.max(dim=-2).values  # (..., C)
        if not self.per_point:
            return self.project(pooled)  # (..., H)
        if groups is None:
            raise ValueError("a per-point PointNet needs the groups of points to average")
        local = gather_rows(features, groups).mean(dim=2)  # (B, T, C)
        return self.project(torch.cat([local, pooled.unsqueeze(-2).expand_as(local)], -1))


class LocalShape(nn.Module):
    """The shape of each token's neighbourhood: ``W max_j MLP(x_j - c_t)`` over its pooled
    input points ``x_j`` relative to the token ``c_t`` (a PointNet++ set abstraction). The
    per-point PointNet sees absolute coordinates only, so it cannot tell a crease or a gap
    from a flat stretch; this branch can. ``W`` starts at zero, so a model grown with it
    computes what it did before."""

    def __init__(self, widths: tuple[int, ...], hidden: int) -> None:
        super().__init__()
        self.mlp = point_mlp(widths)
        self.project = nn.Linear(widths[-1], hidden)
        nn.init.zeros_(self.project.weight)
        nn.init.zeros_(self.project.bias)

    def forward(
        self, points: torch.Tensor, centres: torch.Tensor, groups: torch.Tensor
    ) -> torch.Tensor:
        """``points`` (B, M, 3), ``centres`` (B, T, 3), ``groups`` (B, T, K) -> (B, T, H)."""
        relative = gather_rows(points, groups) - centres.unsqueeze(2)  # (B, T, K, 3)
        return self.project(self.mlp(relative).max(dim=2).values)


class Attention(nn.Module):
    """Multi-head attention of queries (B, Lq, H) over a context (B, Lk, H)."""

    def __init__(self, hidden: int, heads: int, dropout: float) -> None:
        super().__init__()
        self.heads, self.dropout = heads, dropout
        self.query, self.key, self.value = (nn.Linear(hidden, hidden) for _ in range(3))
        self.out = nn.Linear(hidden, hidden)

    def _split(self, x: torch.Tensor) -> torch.Tensor:
        *lead, length, hidden = x.shape
        return x.reshape(*lead, length, self.heads, hidden // self.heads).transpose(-3, -2)

    def forward(
        self, x: torch.Tensor, context: torch.Tensor, key_mask: torch.Tensor | None = None
    ) -> torch.Tensor:
        q, k, v = (
            self._split(self.query(x)),
            self._split(self.key(context)),
            self._split(self.value(context)),
        )
        mask = None if key_mask is None else key_mask[:, None, None, :]  # (B, 1, 1, Lk)
        drop = self.dropout if self.training else 0.0
        out = F.scaled_dot_product_attention(q, k, v, attn_mask=mask, dropout_p=drop)
        return self.out(out.transpose(-3, -2).flatten(-2))


@dataclass
class Neighbourhood:
    """The K nearest tokens of every token: ``index`` (B, T, K), ``relative`` (B, T, K, 3)
    the offsets p_i - p_j to them."""

    index: torch.Tensor
    relative: torch.Tensor

    @staticmethod
    def of(xyz: torch.Tensor, distances: torch.Tensor, k: int) -> Neighbourhood:
        index = distances.topk(k, dim=-1, largest=False).indices  # (B, T, K), nearest first
        return Neighbourhood(index, xyz.unsqueeze(2) - gather_rows(xyz, index))

    def nearest(self, k: int) -> Neighbourhood:
        """The ``k`` <= K nearest of these neighbours (topk sorts them nearest first)."""
        if not 1 <= k <= self.index.shape[-1]:
            raise ValueError(f"{k} nearest of {self.index.shape[-1]} neighbours: expected 1..K")
        return Neighbourhood(self.index[..., :k], self.relative[..., :k, :])


class LocalAttention(Attention):
    """Each token attends to its K nearest tokens, with a relative position encoding.

    Implemented as dense attention over the T tokens with an additive mask: -inf outside the
    neighbour set, and a learned bias MLP(p_i - p_j) per head inside it. The MLP runs on the
    K neighbour offsets only and is scattered into the T x T mask (T / K times less work than
    on every pair); for the token counts used here (T <= 500) the dense attention itself is
    faster than gathering K neighbours' keys per token.
    """

    def __init__(self, hidden: int, heads: int, dropout: float) -> None:
        super().__init__(hidden, heads, dropout)
        self.position = nn.Sequential(nn.Linear(3, 16), nn.GELU(), nn.Linear(16, heads))

    def forward_local(self, x: torch.Tensor, neighbourhood: Neighbourhood) -> torch.Tensor:
        """``x`` (B, T, H) attending over each token's ``neighbourhood``."""
        b, t, _ = x.shape
        index = neighbourhood.index[:, None].expand(-1, self.heads, -1, -1)  # (B, heads, T, K)
        values = self.position(neighbourhood.relative).permute(0, 3, 1, 2)  # (B, heads, T, K)
        bias = values.new_full((b, self.heads, t, t), float("-inf")).scatter(3, index, values)
        q, k, v = self._split(self.query(x)), self._split(self.key(x)), self._split(self.value(x))
        drop = self.dropout if self.training else 0.0
        out = F.scaled_dot_product_attention(q, k, v, attn_mask=bias.to(x.dtype), dropout_p=drop)
        return self.out(out.transpose(-3, -2).flatten(-2))


def _feed_forward(hidden: int, ratio: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Linear(hidden, ratio * hidden), nn.GELU(), nn.Linear(ratio * hidden, hidden)
    )


class GPATLayer(nn.Module):
    """Point self-attention (local or global), part self-attention, two cross-attentions, FFNs."""

    def __init__(self, config: GPATConfig, k: int) -> None:
        super().__init__()
        h, heads, p = config.hidden, config.heads, config.dropout
        self.k = k
        self.local = config.kind != "tf" and k < config.num_tokens  # tf: global everywhere
        self.point_attention = LocalAttention(h, heads, p) if self.local else Attention(h, heads, p)
        self.part_attention = Attention(h, heads, p)
        self.point_to_part = Attention(h, heads, p)
        self.part_to_point = Attention(h, heads, p)
        self.point_ffn, self.part_ffn = (
            _feed_forward(h, config.ffn_ratio),
            _feed_forward(h, config.ffn_ratio),
        )
        self.norms = nn.ModuleList(nn.LayerNorm(h) for _ in range(8))

    def forward(
        self,
        x: torch.Tensor,  # (B, T, H) token features
        u: torch.Tensor,  # (B, N, H) part features
        part_mask: torch.Tensor,  # (B, N) True for real parts
        neighbourhood: Neighbourhood | None,  # the K nearest tokens; None for global
    ) -> tuple[torch.Tensor, torch.Tensor]:
        n = self.norms
        y = n[0](x)
        if neighbourhood is None:
            x = x + self.point_attention(y, y)
        else:
            x = x + self.point_attention.forward_local(y, neighbourhood)
        y = n[1](u)
        u = u + self.part_attention(y, y, part_mask)
        x = x + self.point_to_part(n[2](x), n[3](u), part_mask)
        u = u + self.part_to_point(n[4](u), n[5](x))
        x = x + self.point_ffn(n[6](x))
        u = u + self.part_ffn(n[7](u))
        return x, u


@dataclass
class GPATOutput:
    """``logits`` (B, T, N) token-part scores (segmenting kinds) or ``pose`` (B, N, 9)."""

    logits: torch.Tensor | None
    pose: torch.Tensor | None
    token_xyz: torch.Tensor  # (B, T, 3)


def rotation_from_6d(x: torch.Tensor) -> torch.Tensor:
    """(..., 6) -> (..., 3, 3): Gram-Schmidt on two predicted columns (Zhou et al. 2019)."""
    a = F.normalize(x[..., :3], dim=-1)
    b = F.normalize(x[..., 3:] - (a * x[..., 3:]).sum(-1, keepdim=True) * a, dim=-1)
    return torch.stack([a, b, torch.cross(a, b, dim=-1)], dim=-1)


class GPAT(nn.Module):
    """Target tokens and parts in, segmentation logits (or part poses) out."""

    def __init__(self, config: GPATConfig) -> None:
        super().__init__()
        self.config = config
        h = config.hidden
        self.target_encoder = PointNet(config.pointnet_widths, h, per_point=True)
        self.local_shape = LocalShape(LOCAL_SHAPE_WIDTHS, h) if config.local_shape else None
        self.part_encoder = PointNet(config.pointnet_widths, h, per_point=False)
        self.instance_slots = nn.Embedding(config.max_parts, h)
        self.layers = nn.ModuleList(GPATLayer(config, k) for k in config.k_schedule)
        self.final_point, self.final_part = nn.LayerNorm(h), nn.LayerNorm(h)
        if config.kind == "reg":
            self.pose_head = nn.Sequential(nn.Linear(h, h), nn.GELU(), nn.Linear(h, 9))
        else:
            self.point_head = nn.Sequential(nn.Linear(h, h), nn.GELU(), nn.Linear(h, h))
            self.part_head = nn.Sequential(nn.Linear(h, h), nn.GELU(), nn.Linear(h, h))

    def random_slots(self, part_mask: torch.Tensor) -> torch.Tensor:
        """(B, N) distinct instance slots per sample, a random permutation of 0..max_parts-1."""
        b, n = part_mask.shape
        noise = torch.rand(b, self.config.max_parts, device=part_mask.device)
        return noise.argsort(dim=1)[:, :n]

    def forward(
        self,
        target: torch.Tensor,  # (B, M, 3), FPS-ordered
        parts: torch.Tensor,  # (B, N, P, 3)
        part_mask: torch.Tensor,  # (B, N) bool
        slots: torch.Tensor | None = None,  # (B, N) instance slots; random in training
    ) -> GPATOutput:
        config = self.config
        b, m, _ = target.shape
        t = min(config.num_tokens, m)
        if slots is None:
            if self.training:
                slots = self.random_slots(part_mask)
            else:
                slots = torch.arange(parts.shape[1], device=parts.device).expand(b, -1)
        xyz = target[:, :t]  # (B, T, 3)
        pool = knn_indices(xyz, target, min(config.pool_neighbours, m))
        x = self.target_encoder(target, pool)  # (B, T, H)
        if self.local_shape is not None:
            x = x + self.local_shape(target, xyz, pool)
        u = self.part_encoder(parts) + self.instance_slots(slots)  # (B, N, H)
        # neighbour sets once per forward: the largest local k's, the smaller ones its prefixes
        local_k = [min(layer.k, t) for layer in self.layers if layer.local]
        widest = Neighbourhood.of(xyz, torch.cdist(xyz, xyz), max(local_k)) if local_k else None
        for layer in self.layers:
            neighbourhood = widest.nearest(min(layer.k, t)) if layer.local else None
            x, u = layer(x, u, part_mask, neighbourhood)
        x, u = self.final_point(x), self.final_part(u)
        if config.kind == "reg":
            return GPATOutput(None, self.pose_head(u), xyz)
        logits = torch.einsum("bth,bnh->btn", self.point_head(x), self.part_head(u)) / math.sqrt(
            config.hidden
        )
        logits = logits.masked_fill(~part_mask[:, None, :], float("-inf"))
        return GPATOutput(logits, None, xyz)


def point_logits(output: GPATOutput, points: torch.Tensor) -> torch.Tensor:
    """(B, M, N) logits of every target point: those of its nearest token."""
    nearest = torch.cdist(points, output.token_xyz).argmin(dim=-1)  # (B, M)
    index = nearest.unsqueeze(-1).expand(-1, -1, output.logits.shape[-1])
    return output.logits.gather(1, index)
