# mypy: disable-error-code="arg-type,call-arg"
# (transformers types config kwargs narrowly; the builders pass documented keyword values)
"""Tiny random-weight checkpoints for tests and benchmarks (no download, no real weights).

Each builder writes a directory that loads with the same ``AutoProcessor`` /
``Auto*.from_pretrained`` code as a real checkpoint: Grounding DINO, SAM, SAM 2, SAM 3 and the
VLMs Qwen3.5, Qwen2.5-VL and SmolVLM. Tokenizers are trained locally in milliseconds. Every
builder seeds torch first, so weights do not depend on build order. The outputs are meaningless;
only their structure (shapes, types, loading paths) is real.

torch and transformers are imported inside the builders only.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from optisight.errors import ConfigError

logger = logging.getLogger(__name__)

_WORD_TEXT = (
    "door doorway open frame exit room wall floor chair table box potted plant shelf furniture "
    "obstacle window mirror left right ahead turn go back stop where is the a visible yes no "
    "user assistant system json true false null command reason"
)
WORDS: tuple[str, ...] = tuple(_WORD_TEXT.split(" "))
"""The vocabulary the tiny tokenizers are trained on."""

QWEN_CHAT_TEMPLATE = (
    "{% for message in messages %}{{ '<|im_start|>' + message['role'] + '\\n' }}"
    "{% if message['content'] is string %}{{ message['content'] }}{% else %}"
    "{% for c in message['content'] %}{% if c['type'] == 'image' %}"
    "{{ '<|vision_start|><|image_pad|><|vision_end|>' }}{% elif c['type'] == 'video' %}"
    "{{ '<|vision_start|><|video_pad|><|vision_end|>' }}{% elif c['type'] == 'text' %}"
    "{{ c['text'] }}{% endif %}{% endfor %}{% endif %}{{ '<|im_end|>\\n' }}{% endfor %}"
    "{% if add_generation_prompt %}{{ '<|im_start|>assistant\\n' }}{% endif %}"
)
"""A minimal ChatML template (newlines only inside ``{{ '...\\n' }}``)."""

SMOLVLM_CHAT_TEMPLATE = (
    "{% for message in messages %}{{ '<|im_start|>' + message['role'] | capitalize }}"
    "{{ ':' }}{% if message['content'] is string %}{{ ' ' + message['content'] }}{% else %}"
    "{% for c in message['content'] %}{% if c['type'] == 'image' %}{{ '<image>' }}"
    "{% elif c['type'] == 'text' %}{{ ' ' + c['text'] }}{% endif %}{% endfor %}{% endif %}"
    "{{ '<end_of_utterance>\\n' }}{% endfor %}"
    "{% if add_generation_prompt %}{{ 'Assistant:' }}{% endif %}"
)
"""A minimal SmolVLM-style template."""

QWEN_SPECIALS: tuple[str, ...] = (
    "<|endoftext|>",
    "<|im_start|>",
    "<|im_end|>",
    "<|vision_start|>",
    "<|vision_end|>",
    "<|image_pad|>",
    "<|video_pad|>",
)


def seed() -> None:
    """Seed torch so that weights do not depend on build order."""
    import torch

    torch.manual_seed(0)


def _corpus() -> list[str]:
    line = " ".join(WORDS)
    return [line, line.upper(), line.title(), '{ } [ ] : , . " 0 1 2 3 4 5 6 7 8 9']


def train_byte_bpe(vocab_size: int = 500, end_of_word_suffix: str | None = None) -> Any:
    """A tiny byte-level BPE ``tokenizers.Tokenizer`` trained on :data:`WORDS`.

    Args:
        vocab_size: Target vocabulary size.
        end_of_word_suffix: ``"</w>"`` for a CLIP-style tokenizer, else ``None``.
    """
    from tokenizers import Tokenizer, decoders, models, pre_tokenizers, trainers

    model_kw: dict[str, Any] = {}
    trainer_kw: dict[str, Any] = {}
    if end_of_word_suffix:
        model_kw["end_of_word_suffix"] = end_of_word_suffix
        trainer_kw["end_of_word_suffix"] = end_of_word_suffix
    tk = Tokenizer(models.BPE(**model_kw))
    tk.pre_tokenizer = pre_tokenizers.ByteLevel(add_prefix_space=False)
    tk.decoder = decoders.ByteLevel()
    trainer = trainers.BpeTrainer(
        vocab_size=vocab_size, initial_alphabet=pre_tokenizers.ByteLevel.alphabet(), **trainer_kw
    )
    tk.train_from_iterator(_corpus(), trainer=trainer)
    return tk


def _vocab_merges(tk: Any) -> tuple[dict[str, int], list[tuple[str, str]]]:
    model = json.loads(tk.to_str())["model"]
    merges = [tuple(m.split(" ")) if isinstance(m, str) else tuple(m) for m in model["merges"]]
    return dict(model["vocab"]), merges  # type: ignore[return-value]


def qwen_tokenizer(cls: Any) -> Any:
    """A tiny ChatML tokenizer of class ``cls`` with the Qwen vision specials."""
    vocab, merges = _vocab_merges(train_byte_bpe())
    for s in QWEN_SPECIALS:
        vocab.setdefault(s, len(vocab))
    tok = cls(
        vocab=vocab,
        merges=merges,
        eos_token="<|im_end|>",
        pad_token="<|endoftext|>",
        unk_token="<|endoftext|>",
    )
    tok.add_tokens(list(QWEN_SPECIALS), special_tokens=True)
    tok.chat_template = QWEN_CHAT_TEMPLATE
    return tok


def build_grounding_dino(out: Path) -> None:
    """Grounding DINO (Swin backbone, BERT text encoder)."""
    from transformers import (
        BertTokenizer,
        GroundingDinoConfig,
        GroundingDinoForObjectDetection,
        GroundingDinoImageProcessor,
        GroundingDinoProcessor,
        SwinConfig,
    )

    seed()
    words = sorted(set(WORDS))
    vocab = {
        w: i for i, w in enumerate(["[PAD]", "[UNK]", "[CLS]", "[SEP]", "[MASK]", ".", ",", *words])
    }
    tok = BertTokenizer(vocab=vocab, do_lower_case=True, model_max_length=32)
    backbone = SwinConfig(
        image_size=64,
        patch_size=4,
        window_size=7,
        embed_dim=8,
        depths=[1, 1, 1, 1],
        num_heads=[1, 1, 1, 1],
        out_indices=[2, 3, 4],
    )
    text = dict(
        model_type="bert",
        vocab_size=len(vocab),
        hidden_size=16,
        num_hidden_layers=1,
        num_attention_heads=2,
        intermediate_size=16,
        max_position_embeddings=32,
    )
    cfg = GroundingDinoConfig(
        backbone_config=backbone,
        text_config=text,
        d_model=32,
        encoder_layers=1,
        decoder_layers=2,
        encoder_attention_heads=2,
        decoder_attention_heads=2,
        encoder_ffn_dim=32,
        decoder_ffn_dim=32,
        num_queries=10,
        num_feature_levels=4,
        encoder_n_points=2,
        decoder_n_points=2,
        max_text_len=32,
    )
    model = GroundingDinoForObjectDetection(cfg).eval()
    image_proc = GroundingDinoImageProcessor(size={"shortest_edge": 64, "longest_edge": 96})
    GroundingDinoProcessor(image_processor=image_proc, tokenizer=tok).save_pretrained(out)
    model.save_pretrained(out)


def build_sam(out: Path) -> None:
    """SAM (v1), box-prompted masks."""
    from transformers import (
        SamConfig,
        SamImageProcessor,
        SamMaskDecoderConfig,
        SamModel,
        SamProcessor,
        SamPromptEncoderConfig,
        SamVisionConfig,
    )

    seed()
    cfg = SamConfig(
        vision_config=SamVisionConfig(
            image_size=64,
            patch_size=8,
            hidden_size=32,
            output_channels=16,
            num_hidden_layers=2,
            num_attention_heads=2,
            window_size=4,
            global_attn_indexes=[1],
            num_pos_feats=8,
            mlp_ratio=2.0,
        ),
        prompt_encoder_config=SamPromptEncoderConfig(
            image_size=64, patch_size=8, hidden_size=16, mask_input_channels=4
        ),
        mask_decoder_config=SamMaskDecoderConfig(
            hidden_size=16,
            mlp_dim=32,
            num_hidden_layers=2,
            num_attention_heads=2,
            iou_head_hidden_dim=16,
        ),
    )
    SamModel(cfg).eval().save_pretrained(out)
    image_proc = SamImageProcessor(
        size={"longest_edge": 64},
        pad_size={"height": 64, "width": 64},
        mask_size={"longest_edge": 16},
        mask_pad_size={"height": 16, "width": 16},
    )
    SamProcessor(image_processor=image_proc).save_pretrained(out)


def build_sam2(out: Path) -> None:
    """SAM 2 (Hiera backbone), box-prompted masks."""
    from transformers import (
        Sam2Config,
        Sam2HieraDetConfig,
        Sam2ImageProcessor,
        Sam2MaskDecoderConfig,
        Sam2Model,
        Sam2Processor,
        Sam2PromptEncoderConfig,
        Sam2VisionConfig,
    )

    seed()
    hiera = Sam2HieraDetConfig(
        hidden_size=8,
        image_size=128,
        patch_stride=4,
        patch_kernel_size=7,
        patch_padding=3,
        blocks_per_stage=[1, 1, 2, 1],
        embed_dim_per_stage=[8, 16, 32, 64],
        num_attention_heads_per_stage=[1, 1, 2, 2],
        window_size_per_stage=[4, 4, 4, 4],
        global_attention_blocks=[3],
        window_positional_embedding_background_size=[4, 4],
    )
    cfg = Sam2Config(
        vision_config=Sam2VisionConfig(
            backbone_config=hiera,
            backbone_channel_list=[64, 32, 16, 8],
            backbone_feature_sizes=[[32, 32], [16, 16], [8, 8]],
            fpn_hidden_size=16,
        ),
        prompt_encoder_config=Sam2PromptEncoderConfig(
            image_size=128, patch_size=16, hidden_size=16, mask_input_channels=4
        ),
        mask_decoder_config=Sam2MaskDecoderConfig(
            hidden_size=16,
            mlp_dim=32,
            num_hidden_layers=2,
            num_attention_heads=2,
            iou_head_hidden_dim=16,
        ),
    )
    Sam2Model(cfg).eval().save_pretrained(out)
    image_proc = Sam2ImageProcessor(
        size={"height": 128, "width": 128}, mask_size={"height": 32, "width": 32}
    )
    Sam2Processor(image_processor=image_proc).save_pretrained(out)


def build_sam3(out: Path) -> None:
    """SAM 3, text-prompted instance segmentation (CLIP text encoder)."""
    from transformers import (
        CLIPTokenizer,
        Sam3Config,
        Sam3DETRDecoderConfig,
        Sam3DETREncoderConfig,
        Sam3GeometryEncoderConfig,
        Sam3ImageProcessor,
        Sam3MaskDecoderConfig,
        Sam3Model,
        Sam3Processor,
        Sam3VisionConfig,
        Sam3ViTConfig,
    )

    seed()
    vocab, merges = _vocab_merges(train_byte_bpe(end_of_word_suffix="</w>"))
    for s in ("<|startoftext|>", "<|endoftext|>"):
        vocab.setdefault(s, len(vocab))
    tok = CLIPTokenizer(vocab=vocab, merges=merges)
    layer = dict(num_layers=1, hidden_size=16, num_attention_heads=2, intermediate_size=32)
    cfg = Sam3Config(
        vision_config=Sam3VisionConfig(
            backbone_config=Sam3ViTConfig(
                hidden_size=16,
                intermediate_size=32,
                num_hidden_layers=2,
                num_attention_heads=2,
                image_size=112,
                patch_size=14,
                window_size=4,
                global_attn_indexes=[1],
                pretrain_image_size=112,
            ),
            fpn_hidden_size=16,
            scale_factors=[2.0, 1.0],
            backbone_feature_sizes=[[16, 16], [8, 8]],
        ),
        text_config=dict(
            vocab_size=len(tok),
            hidden_size=16,
            intermediate_size=32,
            projection_dim=16,
            num_hidden_layers=1,
            num_attention_heads=2,
            max_position_embeddings=32,
            bos_token_id=tok.bos_token_id,
            eos_token_id=tok.eos_token_id,
            pad_token_id=tok.pad_token_id,
        ),
        geometry_encoder_config=Sam3GeometryEncoderConfig(**layer),
        detr_encoder_config=Sam3DETREncoderConfig(**layer),
        detr_decoder_config=Sam3DETRDecoderConfig(num_queries=5, **layer),
        mask_decoder_config=Sam3MaskDecoderConfig(
            hidden_size=16, num_upsampling_stages=2, num_attention_heads=2
        ),
    )
    Sam3Model(cfg).eval().save_pretrained(out)
    image_proc = Sam3ImageProcessor(
        size={"height": 112, "width": 112}, mask_size={"height": 32, "width": 32}
    )
    Sam3Processor(image_processor=image_proc, tokenizer=tok).save_pretrained(out)


def _lazy_vlm(name: str) -> Callable[[Path], None]:
    def build(out: Path) -> None:
        from optisight.server import tiny_vlm

        getattr(tiny_vlm, name)(out)

    build.__name__ = name
    return build


BUILDERS: dict[str, Callable[[Path], None]] = {
    "grounding-dino": build_grounding_dino,
    "sam": build_sam,
    "sam2": build_sam2,
    "sam3": build_sam3,
    "qwen3_5": _lazy_vlm("build_qwen3_5"),
    "qwen2_5_vl": _lazy_vlm("build_qwen2_5_vl"),
    "smolvlm": _lazy_vlm("build_smolvlm"),
}
"""Registry: tiny model name -> builder writing a checkpoint directory."""


def make_tiny(out_dir: str | Path, which: Iterable[str] | None = None) -> dict[str, Path]:
    """Write tiny random-weight checkpoints, one sub-directory per model.

    Args:
        out_dir: Parent directory; created if missing. Sub-directories are named after the
            :data:`BUILDERS` keys.
        which: Names to build (default: all).

    Returns:
        Name -> checkpoint directory.

    Raises:
        ConfigError: An unknown name.
        MissingExtraError: torch / transformers are not installed.
    """
    from optisight.server.runtime import require_torch

    require_torch("building tiny models")
    names = list(BUILDERS) if which is None else list(which)
    unknown = [n for n in names if n not in BUILDERS]
    if unknown:
        raise ConfigError(f"unknown tiny model(s) {unknown}; choose from: {', '.join(BUILDERS)}")
    from transformers.utils import logging as hf_logging

    hf_logging.disable_progress_bar()
    root = Path(out_dir)
    root.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    for name in names:
        path = root / name
        path.mkdir(parents=True, exist_ok=True)
        BUILDERS[name](path)
        logger.info("wrote tiny %s to %s", name, path)
        paths[name] = path
    return paths
