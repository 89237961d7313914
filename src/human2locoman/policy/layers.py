"""Building blocks shared by the policies: MLP, cross-attention token pools, ResNet-18 feature maps.

Shapes: ``B`` batch, ``Q`` query tokens, ``N`` context tokens, ``C`` hidden width.
"""

from __future__ import annotations

import math
import typing
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Literal

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch.nn.utils.fusion import fuse_conv_bn_weights

from human2locoman.errors import ConfigError, DataError

BackboneNorm = Literal["group", "batch", "frozen_batch"]
BackboneName = Literal["resnet18", "conv"]
RESNET18_CHANNELS = 512
CONV_STRIDED_LAYERS = 3
"""The small CNN's first three layers halve the resolution (output stride 8)."""


class MLP(nn.Sequential):
    """``(..., in_dim)`` -> ``(..., widths[-1])``: linear layers with ReLU between them (none after the last)."""

    def __init__(self, in_dim: int, widths: Sequence[int]) -> None:
        layers: list[nn.Module] = []
        for i, width in enumerate(widths):
            layers.append(nn.Linear(in_dim if i == 0 else widths[i - 1], width))
            if i < len(widths) - 1:
                layers.append(nn.ReLU())
        super().__init__(*layers)


class CrossAttention(nn.Module):
    """Pre-norm multi-head cross-attention with a residual: ``(B, Q, C)`` attends to ``(B, N, C_ctx)``.

    The inner width ``heads * head_dim`` is free (it need not equal ``C``), as the paper's tables ask.
    """

    def __init__(self, dim: int, context_dim: int, heads: int, head_dim: int, dropout: float) -> None:
        super().__init__()
        inner = heads * head_dim
        self.heads, self.head_dim, self.dropout = heads, head_dim, dropout
        self.norm_query = nn.LayerNorm(dim)
        self.norm_context = nn.LayerNorm(context_dim)
        self.to_query = nn.Linear(dim, inner)
        self.to_key_value = nn.Linear(context_dim, 2 * inner)
        self.to_out = nn.Linear(inner, dim)

    def forward(self, queries: Tensor, context: Tensor) -> Tensor:
        batch, n_query, _ = queries.shape
        n_context = context.shape[1]
        q = self.to_query(self.norm_query(queries)).view(batch, n_query, self.heads, self.head_dim).transpose(1, 2)
        kv = self.to_key_value(self.norm_context(context)).view(batch, n_context, 2, self.heads, self.head_dim)
        k, v = kv.permute(2, 0, 3, 1, 4).unbind(0)
        out = F.scaled_dot_product_attention(q, k, v, dropout_p=self.dropout if self.training else 0.0)
        return queries + self.to_out(out.transpose(1, 2).reshape(batch, n_query, -1))


class TokenPool(nn.Module):
    """``num_tokens`` learned queries cross-attend to a context: ``(B, N, C_ctx)`` -> ``(B, num_tokens, C)``."""

    def __init__(self, num_tokens: int, dim: int, context_dim: int, heads: int, head_dim: int, dropout: float) -> None:
        super().__init__()
        self.queries = nn.Parameter(torch.randn(num_tokens, dim) * 0.02)
        self.attention = CrossAttention(dim, context_dim, heads, head_dim, dropout)

    def forward(self, context: Tensor) -> Tensor:
        queries = self.queries.unsqueeze(0).expand(context.shape[0], -1, -1)
        return self.attention(queries, context)


def sine_position_2d(height: int, width: int, dim: int, device: torch.device | None = None) -> Tensor:
    """Fixed 2D sine/cosine position code ``(height * width, dim)``, row-major like a flattened feature map."""
    if dim % 4:
        raise ConfigError(f"sine position code: hidden width {dim} must be divisible by 4")
    quarter = dim // 4
    freqs = torch.exp(torch.arange(quarter, device=device) * (-math.log(10000.0) / quarter))
    ys = torch.arange(height, device=device, dtype=torch.float32)[:, None] * freqs
    xs = torch.arange(width, device=device, dtype=torch.float32)[:, None] * freqs
    code_y = torch.cat([ys.sin(), ys.cos()], dim=-1)[:, None, :].expand(height, width, -1)
    code_x = torch.cat([xs.sin(), xs.cos()], dim=-1)[None, :, :].expand(height, width, -1)
    return torch.cat([code_y, code_x], dim=-1).reshape(height * width, dim)


def _norm_layer(norm: BackboneNorm) -> Callable[[int], nn.Module]:
    from torchvision.ops import FrozenBatchNorm2d

    if norm == "group":
        return lambda channels: nn.GroupNorm(32, channels)
    if norm == "frozen_batch":
        return FrozenBatchNorm2d
    return nn.BatchNorm2d


class ResNet18Features(nn.Sequential):
    """torchvision's ResNet-18 without pooling and classifier (its children, same state-dict keys)."""

    def fold_batchnorm(self) -> None:
        """Fold every eval-mode BatchNorm into the convolution it follows, in place (for inference only).

        The folded convolution computes ``bn(conv(x))`` in one step; a GroupNorm backbone is left as it is.
        """
        from torchvision.models.resnet import BasicBlock

        pairs: list[tuple[nn.Module, str, str]] = [(self, "0", "1")]
        for block in self.modules():
            if isinstance(block, BasicBlock):
                pairs += [(block, "conv1", "bn1"), (block, "conv2", "bn2")]
                if block.downsample is not None:
                    pairs.append((block.downsample, "0", "1"))
        fold_batchnorm_pairs(self, pairs)


def fold_batchnorm_pairs(backbone: nn.Module, pairs: Sequence[tuple[nn.Module, str, str]]) -> None:
    """Fold each ``(parent, conv_name, norm_name)`` eval-mode BatchNorm into its convolution, in place; the norm
    becomes an identity (a GroupNorm is left as it is). ``backbone`` must be in eval mode (running statistics)."""
    from torchvision.ops import FrozenBatchNorm2d

    if backbone.training:
        raise RuntimeError("fold_batchnorm needs the backbone in eval mode (it uses the running statistics)")
    for parent, conv_name, norm_name in pairs:
        norm = getattr(parent, norm_name)
        if isinstance(norm, nn.BatchNorm2d | FrozenBatchNorm2d):
            conv = getattr(parent, conv_name)
            mean, var = typing.cast(Tensor, norm.running_mean), typing.cast(Tensor, norm.running_var)
            conv.weight, conv.bias = fuse_conv_bn_weights(
                conv.weight, conv.bias, mean, var, norm.eps, norm.weight, norm.bias
            )
            setattr(parent, norm_name, nn.Identity())


def resnet18_features(norm: BackboneNorm = "batch", pretrained: str | None = None) -> ResNet18Features:
    """ResNet-18 without pooling and classifier: ``(B, 3, H, W)`` -> ``(B, 512, ceil(H/32), ceil(W/32))``.

    Built with ``weights=None`` (nothing is downloaded); ``pretrained`` is a LOCAL torchvision state dict
    (``.pth`` or ``.safetensors``) loaded into it, its classifier weights ignored.
    """
    from torchvision.models import resnet18

    net = resnet18(weights=None, norm_layer=_norm_layer(norm))
    if pretrained is not None:
        state = _load_state_dict(Path(pretrained))
        state = {k: v for k, v in state.items() if not k.startswith("fc.")}
        try:
            missing, unexpected = net.load_state_dict(state, strict=False)
        except RuntimeError as exc:
            raise DataError(pretrained, f"not a ResNet-18 state dict ({str(exc).splitlines()[-1].strip()})") from None
        missing = [k for k in missing if not k.startswith("fc.")]
        if missing or unexpected:
            raise DataError(
                pretrained, f"not a ResNet-18 state dict (missing {missing[:3]}, unexpected {unexpected[:3]})"
            )
    return ResNet18Features(*list(net.children())[:-2])


def _load_state_dict(path: Path) -> dict[str, Tensor]:
    if not path.is_file():
        raise DataError(path, "pretrained backbone file not found")
    try:
        if path.suffix == ".safetensors":
            from safetensors.torch import load_file

            return load_file(str(path))
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise DataError(path, f"cannot read pretrained backbone ({type(exc).__name__})") from None
    if not isinstance(state, dict):
        raise DataError(path, "pretrained backbone file does not hold a state dict")
    return state


class ConvFeatures(nn.Sequential):
    """A small CNN, the CPU-scale image encoder: ``(B, 3, H, W)`` -> ``(B, widths[-1], ceil(H/8), ceil(W/8))``.

    One 3x3 convolution per width, each followed by the norm and a ReLU; the first three have stride 2.
    """

    def __init__(self, widths: Sequence[int], norm: BackboneNorm) -> None:
        if len(widths) < CONV_STRIDED_LAYERS or any(w < 1 for w in widths):
            raise ConfigError(f"policy.conv_widths must be >= {CONV_STRIDED_LAYERS} positive widths, got {widths}")
        make_norm = _norm_layer(norm)
        layers: list[nn.Module] = []
        for i, width in enumerate(widths):
            stride = 2 if i < CONV_STRIDED_LAYERS else 1
            in_channels = 3 if i == 0 else widths[i - 1]
            layers += [nn.Conv2d(in_channels, width, 3, stride, padding=1, bias=False), make_norm(width), nn.ReLU()]
        super().__init__(*layers)
        self.channels = widths[-1]

    def fold_batchnorm(self) -> None:
        """Fold every eval-mode BatchNorm into the convolution before it, in place (inference only)."""
        fold_batchnorm_pairs(self, [(self, str(i - 1), str(i)) for i in range(1, len(self), 3)])


def image_backbone(
    name: BackboneName, norm: BackboneNorm, pretrained: str | None, conv_widths: Sequence[int]
) -> tuple[nn.Module, int]:
    """The image encoder ``name`` and its output channels: ResNet-18 (the paper's) or the small CNN."""
    if name == "conv":
        if pretrained is not None:
            raise ConfigError("policy.pretrained_backbone is a ResNet-18 state dict: it needs backbone 'resnet18'")
        net = ConvFeatures(conv_widths, norm)
        return net, net.channels
    return resnet18_features(norm, pretrained), RESNET18_CHANNELS


class ImageFeatures(nn.Module):
    """An image encoder's feature map as tokens with a 2D sine position code: ``(B, 3, H, W)`` -> ``(B, h*w, C)``.

    A 1x1 convolution projects the backbone's channels to the hidden width ``C``. ``channels_last`` runs the
    convolutions in NHWC memory format (faster on CPU and tensor cores).
    """

    def __init__(
        self,
        dim: int,
        norm: BackboneNorm,
        pretrained: str | None,
        channels_last: bool,
        backbone: BackboneName = "resnet18",
        conv_widths: Sequence[int] = (),
    ) -> None:
        super().__init__()
        self.backbone, channels = image_backbone(backbone, norm, pretrained, conv_widths)
        self.project = nn.Conv2d(channels, dim, kernel_size=1)
        self.channels_last = channels_last
        if channels_last:
            self.to(memory_format=torch.channels_last)

    def feature_map(self, images: Tensor) -> Tensor:
        """``(B, 3, H, W)`` -> backbone output ``(B, channels, h, w)``."""
        if self.channels_last:
            images = images.contiguous(memory_format=torch.channels_last)
        return self.backbone(images)

    def tokens(self, feature_map: Tensor) -> Tensor:
        """``(B, channels, h, w)`` -> projected tokens with position code ``(B, h*w, C)``."""
        projected = self.project(feature_map)
        _, dim, height, width = projected.shape
        position = sine_position_2d(height, width, dim, projected.device).to(projected.dtype)
        return projected.flatten(2).transpose(1, 2) + position

    def forward(self, images: Tensor) -> Tensor:
        return self.tokens(self.feature_map(images))


class ProprioFeatures(nn.Module):
    """A proprio vector as ``num_features`` feature tokens: ``(B, D)`` -> ``(B, num_features, C)``.

    An MLP of the given widths, then a linear layer that emits ``num_features`` tokens of width ``C``
    (each with a learned embedding). Several feature tokens keep the queries of a later cross-attention
    from all receiving one identical vector (softmax over a single key is 1).
    """

    def __init__(self, in_dim: int, widths: Sequence[int], dim: int, num_features: int) -> None:
        super().__init__()
        self.num_features, self.dim = num_features, dim
        self.mlp = MLP(in_dim, widths)
        self.to_tokens = nn.Linear(widths[-1], num_features * dim)
        self.embedding = nn.Parameter(torch.randn(num_features, dim) * 0.02)

    def forward(self, x: Tensor) -> Tensor:
        hidden = F.relu(self.mlp(x))
        return self.to_tokens(hidden).view(x.shape[0], self.num_features, self.dim) + self.embedding


class ChunkHead(nn.Module):
    """An h-step action chunk from trunk tokens: ``(B, N, C)`` -> ``(B, h, out_dim)``.

    ``h`` learned step queries cross-attend to the tokens, then a layer norm and a linear layer.
    The attention module is named ``cross_attn`` like the tokenizers'.
    """

    def __init__(self, chunk_size: int, dim: int, out_dim: int, heads: int, head_dim: int, dropout: float) -> None:
        super().__init__()
        self.cross_attn = TokenPool(chunk_size, dim, dim, heads, head_dim, dropout)
        self.norm = nn.LayerNorm(dim)
        self.out = nn.Linear(dim, out_dim)

    def forward(self, tokens: Tensor) -> Tensor:
        return self.out(self.norm(self.cross_attn(tokens)))


class ImageTokenizer(nn.Module):
    """Camera views -> ``num_tokens`` tokens: ``[(B, 3, H_i, W_i)] * views`` -> ``(B, num_tokens, C)``.

    One image encoder (``features``, finetuned) encodes every view it is given; each view's tokens get a
    learned view embedding; learned queries cross-attend to all of them (``cross_attn``).
    """

    def __init__(
        self, features: ImageFeatures, num_views: int, num_tokens: int, dim: int, heads: int, head_dim: int,
        dropout: float,
    ) -> None:  # fmt: skip
        super().__init__()
        self.features = features
        self.view_embedding = nn.Parameter(torch.zeros(num_views, dim))
        self.cross_attn = TokenPool(num_tokens, dim, dim, heads, head_dim, dropout)

    def forward(self, images: Sequence[Tensor]) -> Tensor:
        context = torch.cat([self.features(x) + self.view_embedding[i] for i, x in enumerate(images)], dim=1)
        return self.cross_attn(context)


class ProprioTokenizer(nn.Module):
    """A proprio vector -> ``num_tokens`` tokens: ``(B, D)`` -> ``(B, num_tokens, C)`` (MLP, then ``cross_attn``)."""

    def __init__(
        self,
        in_dim: int,
        widths: Sequence[int],
        num_features: int,
        num_tokens: int,
        dim: int,
        heads: int,
        head_dim: int,
        dropout: float,
    ) -> None:
        super().__init__()
        self.features = ProprioFeatures(in_dim, widths, dim, num_features)
        self.cross_attn = TokenPool(num_tokens, dim, dim, heads, head_dim, dropout)

    def forward(self, x: Tensor) -> Tensor:
        return self.cross_attn(self.features(x))


_LAYER_OPTIONS = {"activation": "gelu", "batch_first": True, "norm_first": True}


def transformer_encoder(dim: int, heads: int, feedforward: int, layers: int, dropout: float) -> nn.TransformerEncoder:
    """A pre-norm self-attention stack with a final layer norm: ``(B, N, C)`` -> ``(B, N, C)``."""
    layer = nn.TransformerEncoderLayer(dim, heads, feedforward, **_LAYER_OPTIONS, dropout=dropout)  # type: ignore[arg-type]
    return nn.TransformerEncoder(layer, layers, norm=nn.LayerNorm(dim), enable_nested_tensor=False)


class EncoderDecoderTrunk(nn.Module):
    """Fixed-length encoder-decoder Transformer: ``(B, N_in, C)`` -> ``(B, N_out, C)``.

    Learned input positions are added to the tokens; ``N_out`` learned output queries run through the
    decoder, whose LAST layer (then a layer norm) gives the output. ``padding_mask`` ``(B, N_in)`` bool,
    True = a dummy token that no attention (encoder self-attention, decoder cross-attention) may see.
    """

    def __init__(
        self,
        num_inputs: int,
        num_outputs: int,
        dim: int,
        heads: int,
        feedforward: int,
        encoder_layers: int,
        decoder_layers: int,
        dropout: float,
    ) -> None:
        super().__init__()
        self.input_position = nn.Parameter(torch.randn(num_inputs, dim) * 0.02)
        self.output_queries = nn.Parameter(torch.randn(num_outputs, dim) * 0.02)
        self.encoder = transformer_encoder(dim, heads, feedforward, encoder_layers, dropout)
        self.decoder = nn.TransformerDecoder(
            nn.TransformerDecoderLayer(dim, heads, feedforward, **_LAYER_OPTIONS, dropout=dropout),  # type: ignore[arg-type]
            decoder_layers,
            norm=nn.LayerNorm(dim),
        )

    def forward(self, tokens: Tensor, padding_mask: Tensor | None = None) -> Tensor:
        memory = self.encoder(tokens + self.input_position, src_key_padding_mask=padding_mask)
        queries = self.output_queries.unsqueeze(0).expand(tokens.shape[0], -1, -1)
        return self.decoder(queries, memory, memory_key_padding_mask=padding_mask)
