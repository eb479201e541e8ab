# mypy: disable-error-code="arg-type,call-arg"
# (transformers types config kwargs narrowly; the builders pass documented keyword values)
"""Tiny random-weight VLM checkpoints (Qwen3.5, Qwen2.5-VL, SmolVLM); see :mod:`.tiny`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from optisight.server.tiny import (
    QWEN_CHAT_TEMPLATE,
    QWEN_SPECIALS,
    SMOLVLM_CHAT_TEMPLATE,
    qwen_tokenizer,
    seed,
    train_byte_bpe,
)


def _finish_vlm(model: Any, tok: Any, processor: Any, out: Path) -> None:
    model.generation_config.eos_token_id = tok.eos_token_id
    model.generation_config.pad_token_id = tok.pad_token_id
    model.eval().save_pretrained(out)
    processor.save_pretrained(out)


def build_qwen3_5(out: Path) -> None:
    """Qwen3.5 (``qwen3_5``): hybrid linear/full attention text model plus a ViT."""
    from transformers import (
        Qwen2VLImageProcessor,
        Qwen3_5Config,
        Qwen3_5ForConditionalGeneration,
        Qwen3_5Tokenizer,
        Qwen3VLProcessor,
        Qwen3VLVideoProcessor,
    )

    seed()
    tok = qwen_tokenizer(Qwen3_5Tokenizer)
    ids = {s: tok.convert_tokens_to_ids(s) for s in QWEN_SPECIALS}
    cfg = Qwen3_5Config(
        text_config=dict(
            vocab_size=len(tok),
            hidden_size=64,
            intermediate_size=128,
            num_hidden_layers=2,
            num_attention_heads=2,
            num_key_value_heads=1,
            head_dim=32,
            max_position_embeddings=512,
            layer_types=["linear_attention", "full_attention"],
            linear_key_head_dim=16,
            linear_value_head_dim=16,
            linear_num_key_heads=2,
            linear_num_value_heads=4,
            rope_parameters={
                "rope_type": "default",
                "rope_theta": 10000.0,
                "partial_rotary_factor": 0.25,
                "mrope_section": [2, 1, 1],
                "mrope_interleaved": True,
            },
            eos_token_id=tok.eos_token_id,
            pad_token_id=tok.pad_token_id,
        ),
        vision_config=dict(
            depth=1,
            hidden_size=32,
            intermediate_size=64,
            num_heads=2,
            patch_size=16,
            spatial_merge_size=2,
            temporal_patch_size=2,
            out_hidden_size=64,
            num_position_embeddings=64,
        ),
        image_token_id=ids["<|image_pad|>"],
        video_token_id=ids["<|video_pad|>"],
        vision_start_token_id=ids["<|vision_start|>"],
        vision_end_token_id=ids["<|vision_end|>"],
    )
    model = Qwen3_5ForConditionalGeneration(cfg)
    patch = dict(patch_size=16, temporal_patch_size=2, merge_size=2)
    processor = Qwen3VLProcessor(
        image_processor=Qwen2VLImageProcessor(
            size={"shortest_edge": 32 * 32, "longest_edge": 64 * 64}, **patch
        ),
        tokenizer=tok,
        video_processor=Qwen3VLVideoProcessor(**patch),
        chat_template=QWEN_CHAT_TEMPLATE,
    )
    _finish_vlm(model, tok, processor, out)


def build_qwen2_5_vl(out: Path) -> None:
    """Qwen2.5-VL: Qwen2 text model with M-RoPE plus a windowed ViT."""
    from transformers import (
        Qwen2_5_VLConfig,
        Qwen2_5_VLForConditionalGeneration,
        Qwen2_5_VLProcessor,
        Qwen2Tokenizer,
        Qwen2VLImageProcessor,
        Qwen2VLVideoProcessor,
    )

    seed()
    tok = qwen_tokenizer(Qwen2Tokenizer)
    ids = {s: tok.convert_tokens_to_ids(s) for s in QWEN_SPECIALS}
    cfg = Qwen2_5_VLConfig(
        text_config=dict(
            vocab_size=len(tok),
            hidden_size=64,
            intermediate_size=128,
            num_hidden_layers=2,
            num_attention_heads=4,
            num_key_value_heads=2,
            max_position_embeddings=512,
            rope_parameters={
                "rope_type": "default",
                "rope_theta": 10000.0,
                "mrope_section": [2, 3, 3],
            },
            bos_token_id=None,
            eos_token_id=tok.eos_token_id,
            pad_token_id=tok.pad_token_id,
        ),
        vision_config=dict(
            depth=2,
            hidden_size=32,
            intermediate_size=64,
            num_heads=2,
            patch_size=14,
            spatial_merge_size=2,
            temporal_patch_size=2,
            window_size=56,
            fullatt_block_indexes=[1],
            out_hidden_size=64,
        ),
        image_token_id=ids["<|image_pad|>"],
        video_token_id=ids["<|video_pad|>"],
        vision_start_token_id=ids["<|vision_start|>"],
        vision_end_token_id=ids["<|vision_end|>"],
    )
    model = Qwen2_5_VLForConditionalGeneration(cfg)
    patch = dict(patch_size=14, temporal_patch_size=2, merge_size=2)
    processor = Qwen2_5_VLProcessor(
        image_processor=Qwen2VLImageProcessor(
            size={"shortest_edge": 28 * 28, "longest_edge": 56 * 56}, **patch
        ),
        tokenizer=tok,
        video_processor=Qwen2VLVideoProcessor(**patch),
        chat_template=QWEN_CHAT_TEMPLATE,
    )
    _finish_vlm(model, tok, processor, out)


def build_smolvlm(out: Path) -> None:
    """SmolVLM (Idefics3-style tiling with a Llama text model)."""
    from transformers import (
        PreTrainedTokenizerFast,
        SmolVLMConfig,
        SmolVLMForConditionalGeneration,
        SmolVLMImageProcessor,
        SmolVLMProcessor,
        SmolVLMVideoProcessor,
    )

    seed()
    tok = PreTrainedTokenizerFast(
        tokenizer_object=train_byte_bpe(),
        bos_token="<|im_start|>",
        eos_token="<end_of_utterance>",
        pad_token="<|endoftext|>",
        unk_token="<|endoftext|>",
    )
    tiles = [f"<row_{r}_col_{c}>" for r in range(1, 5) for c in range(1, 5)]
    tok.add_tokens(
        [
            "<|im_start|>",
            "<end_of_utterance>",
            "<|endoftext|>",
            "<image>",
            "<fake_token_around_image>",
            "<global-img>",
            "<video>",
            *tiles,
        ],
        special_tokens=True,
    )
    tok.chat_template = SMOLVLM_CHAT_TEMPLATE
    cfg = SmolVLMConfig(
        vision_config=dict(
            image_size=32,
            patch_size=8,
            hidden_size=32,
            intermediate_size=64,
            num_hidden_layers=1,
            num_attention_heads=2,
        ),
        text_config=dict(
            model_type="llama",
            vocab_size=len(tok),
            hidden_size=64,
            intermediate_size=128,
            num_hidden_layers=2,
            num_attention_heads=4,
            num_key_value_heads=2,
            max_position_embeddings=512,
            bos_token_id=tok.bos_token_id,
            eos_token_id=tok.eos_token_id,
            pad_token_id=tok.pad_token_id,
        ),
        scale_factor=2,
        image_token_id=tok.convert_tokens_to_ids("<image>"),
    )
    model = SmolVLMForConditionalGeneration(cfg)
    image_proc = SmolVLMImageProcessor(
        size={"longest_edge": 64}, max_image_size={"longest_edge": 32}, do_image_splitting=True
    )
    processor = SmolVLMProcessor(
        image_processor=image_proc,
        tokenizer=tok,
        video_processor=SmolVLMVideoProcessor(),
        image_seq_len=4,
        chat_template=SMOLVLM_CHAT_TEMPLATE,
    )
    _finish_vlm(model, tok, processor, out)
