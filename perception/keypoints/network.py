"""A small stacked hourglass network (Newell, Yang and Deng 2016) for keypoint heatmaps.

Input: a batch of RGB crops (B, 3, S, S), floats in [0, 1] with the background set to 0.
Output: one heatmap tensor (B, K, S / stride, S / stride) per stack, first stack first;
every stack is supervised (intermediate supervision) and the last one is used at test
time. Heatmap pixel centres sit on the crop's pixel grid scaled by 1 / stride, so a
heatmap is the crop seen through ``Intrinsics.cropped(..., size=S / stride)``.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional


class Residual(nn.Module):
    """Pre-activation bottleneck block: BN-ReLU-1x1, BN-ReLU-3x3, BN-ReLU-1x1 plus a skip
    (a 1x1 convolution where the channel count changes)."""

    def __init__(self, inputs: int, outputs: int):
        super().__init__()
        middle = max(outputs // 2, 1)
        self.body = nn.Sequential(
            nn.BatchNorm2d(inputs), nn.ReLU(inplace=True), nn.Conv2d(inputs, middle, 1, bias=False),
            nn.BatchNorm2d(middle), nn.ReLU(inplace=True), nn.Conv2d(middle, middle, 3, padding=1, bias=False),
            nn.BatchNorm2d(middle), nn.ReLU(inplace=True), nn.Conv2d(middle, outputs, 1))
        self.skip = nn.Identity() if inputs == outputs else nn.Conv2d(inputs, outputs, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x) + self.skip(x)


class Hourglass(nn.Module):
    """Recursive hourglass of ``depth`` halvings: an upper residual branch at this
    resolution plus max-pool, residual, inner hourglass (or a residual at the bottom),
    residual and nearest up-sampling. The input side must be divisible by 2**depth."""

    def __init__(self, depth: int, channels: int):
        super().__init__()
        self.upper = Residual(channels, channels)
        self.down = Residual(channels, channels)
        self.inner = Hourglass(depth - 1, channels) if depth > 1 else Residual(channels, channels)
        self.up = Residual(channels, channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        low = self.up(self.inner(self.down(functional.max_pool2d(x, 2))))
        return self.upper(x) + functional.interpolate(low, scale_factor=2.0, mode="nearest")


class StackedHourglass(nn.Module):
    """Stem, ``stacks`` hourglasses with a heatmap head each, and re-injection of every
    intermediate prediction and its features into the next stack's input.

    The stem is a 7x7 stride-2 convolution and residual blocks (plus a max-pool when
    ``stride`` is 4), so heatmaps are 1 / ``stride`` of the input side.
    """

    def __init__(self, keypoints: int, channels: int = 32, stacks: int = 2, depth: int = 4, stride: int = 2):
        super().__init__()
        if stride not in (2, 4):
            raise ValueError(f"stride must be 2 or 4, not {stride}")
        self.stride = stride
        half = max(channels // 2, 1)
        stem: list[nn.Module] = [nn.Conv2d(3, half, 7, stride=2, padding=3, bias=False),
                                 nn.BatchNorm2d(half), nn.ReLU(inplace=True), Residual(half, channels)]
        if stride == 4:
            stem.append(nn.MaxPool2d(2))
        stem.append(Residual(channels, channels))
        self.stem = nn.Sequential(*stem)
        self.hourglasses = nn.ModuleList(Hourglass(depth, channels) for _ in range(stacks))
        self.features = nn.ModuleList(
            nn.Sequential(Residual(channels, channels), nn.Conv2d(channels, channels, 1, bias=False),
                          nn.BatchNorm2d(channels), nn.ReLU(inplace=True)) for _ in range(stacks))
        self.heads = nn.ModuleList(nn.Conv2d(channels, keypoints, 1) for _ in range(stacks))
        self.merge_features = nn.ModuleList(nn.Conv2d(channels, channels, 1) for _ in range(stacks - 1))
        self.merge_heatmaps = nn.ModuleList(nn.Conv2d(keypoints, channels, 1) for _ in range(stacks - 1))

    def forward(self, image: torch.Tensor) -> list[torch.Tensor]:
        x = self.stem(image - 0.5)
        heatmaps = []
        stacks = zip(self.hourglasses, self.features, self.heads, strict=True)
        for index, (hourglass, features, head) in enumerate(stacks):
            y = features(hourglass(x))
            heatmap = head(y)
            heatmaps.append(heatmap)
            if index < len(self.merge_features):
                x = x + self.merge_features[index](y) + self.merge_heatmaps[index](heatmap)
        return heatmaps
