"""GPAT model configuration and its presets."""

from __future__ import annotations

from dataclasses import asdict, dataclass

MODEL_KINDS = ("gpat", "tf", "reg")


@dataclass(frozen=True)
class GPATConfig:
    """Sizes of the General Part Assembly Transformer.

    ``k_schedule`` gives, per layer, the number of nearest target tokens each token attends to;
    a value >= ``num_tokens`` means global attention. ``kind`` selects the model: ``gpat``
    (multi-scale local attention), ``tf`` (the paper's TF ablation: global attention in every
    layer, whatever the schedule) or ``reg`` (the Reg ablation: pose regression head instead
    of segmentation).
    The target PointNet runs on the first ``target_input_points`` target points (a farthest
    point prefix of the sample's FPS-ordered cloud); tokens are its first ``num_tokens``.
    ``local_shape`` adds a branch that encodes each token's neighbourhood relative to it
    (:class:`planner.gpat.model.LocalShape`; not in the paper).
    """

    kind: str = "gpat"
    hidden: int = 256
    heads: int = 4
    k_schedule: tuple[int, ...] = (16, 16, 32, 32, 64, 64, 500, 500)
    num_tokens: int = 500
    target_input_points: int = 5000
    part_input_points: int = 1000
    pool_neighbours: int = 16
    pointnet_widths: tuple[int, ...] = (64, 128, 256)
    max_parts: int = 20
    ffn_ratio: int = 2
    dropout: float = 0.0
    local_shape: bool = False

    def __post_init__(self) -> None:
        if self.kind not in MODEL_KINDS:
            raise ValueError(f"unknown model kind {self.kind!r}; expected one of {MODEL_KINDS}")
        for name in ("hidden", "heads", "num_tokens", "target_input_points", "part_input_points",
                     "pool_neighbours", "max_parts", "ffn_ratio"):  # fmt: skip
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name}={value!r}: expected an integer >= 1")
        if not self.pointnet_widths or min(self.pointnet_widths) < 1:
            raise ValueError(f"pointnet_widths={self.pointnet_widths}: expected widths >= 1")
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"dropout={self.dropout!r}: expected [0, 1)")
        if self.hidden % self.heads:
            raise ValueError(f"hidden ({self.hidden}) must be divisible by heads ({self.heads})")
        if not self.k_schedule or min(self.k_schedule) < 1:
            raise ValueError(f"k_schedule={self.k_schedule}: expected one k >= 1 per layer")
        if self.num_tokens > self.target_input_points:
            raise ValueError(
                f"num_tokens ({self.num_tokens}) exceeds target_input_points "
                f"({self.target_input_points})"
            )

    @property
    def layers(self) -> int:
        return len(self.k_schedule)

    def to_dict(self) -> dict:
        return asdict(self)

    @staticmethod
    def from_dict(data: dict) -> GPATConfig:
        data = dict(data)
        for key in ("k_schedule", "pointnet_widths"):
            if key in data:
                data[key] = tuple(data[key])
        return GPATConfig(**data)


PRESETS: dict[str, GPATConfig] = {
    "paper": GPATConfig(),
    "small": GPATConfig(
        hidden=128,
        heads=4,
        k_schedule=(16, 16, 32, 32, 256, 256),
        num_tokens=256,
        target_input_points=1024,
        part_input_points=128,
        pointnet_widths=(64, 64, 128),
    ),
}


def preset(name: str, kind: str = "gpat") -> GPATConfig:
    """A named preset (``paper`` or ``small``) for a model kind."""
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; expected one of {', '.join(PRESETS)}")
    base = PRESETS[name].to_dict()
    base["kind"] = kind
    return GPATConfig.from_dict(base)
