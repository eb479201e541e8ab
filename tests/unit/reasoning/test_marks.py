"""Set-of-marks protocol: mark values, the parser's mark field, prompts, drawing, old traces."""

from __future__ import annotations

import json

import numpy as np
import pytest

from optisight.errors import ConfigError
from optisight.reasoning.base import ReasonerContext
from optisight.reasoning.marks import MARK_COLOURS, draw_marks, read_mark
from optisight.reasoning.parse import parse_reply
from optisight.reasoning.prompts import render_prompt
from optisight.reasoning.schema import REASONER_API_VERSION, NextAction, Reply
from optisight.types import Mark

A = NextAction


def _marks() -> tuple[Mark, ...]:
    return (
        Mark(1, "mirror", (10, 20, 60, 150), {"width_m": 0.8, "depth_beyond_m": 0.0}),
        Mark(2, "doorway", (100, 30, 150, 160), {"width_m": 0.9, "depth_beyond_m": 3.1}),
    )


@pytest.mark.parametrize(
    ("text", "mark", "visible"),
    [
        ('{"target_visible": true, "mark": 2, "next_action": "approach_target"}', 2, True),
        ('{"target_visible": true, "mark": "#2", "next_action": "approach_target"}', 2, True),
        ('{"target_visible": true, "mark": "mark 2", "next_action": "approach_target"}', 2, True),
        ('{"mark": 1, "next_action": "approach_target"}', 1, True),
        ('{"target_visible": false, "mark": "none", "next_action": "turn_left"}', None, False),
        ('{"target_visible": false, "mark": 0, "next_action": "turn_left"}', None, False),
        ('{"target_visible": false, "mark": null, "next_action": "turn_left"}', None, False),
        ("target_visible: yes\nmark: #2\nnext_action: approach", 2, True),
        ("2", 2, True),
        ("Mark 1.", 1, True),
    ],
)
def test_parser_reads_the_offered_mark(text: str, mark: int | None, visible: bool) -> None:
    parsed = parse_reply(text, marks=(1, 2))
    assert parsed.parse_ok, parsed.notes
    assert parsed.mark == mark
    assert parsed.target_visible is visible


def test_a_mark_that_was_not_offered_is_rejected_with_a_note() -> None:
    text = '{"target_visible": true, "mark": 7, "next_action": "approach_target"}'
    parsed = parse_reply(text, marks=(1, 2), fallback_action=A.SCAN_AROUND)
    assert parsed.mark is None
    assert not parsed.parse_ok
    assert parsed.next_action is A.SCAN_AROUND
    assert any("mark 7 was not offered (offered: 1, 2)" in n for n in parsed.notes)


def test_a_mark_without_marks_offered_is_ignored_and_a_bare_number_is_not_a_mark() -> None:
    text = '{"target_visible": true, "mark": 1, "next_action": "approach_target"}'
    parsed = parse_reply(text)
    assert parsed.mark is None and parsed.parse_ok
    assert any("no marks were offered" in n for n in parsed.notes)
    assert parse_reply("2").parse_mode == "fallback"


def test_mark_of_a_target_reported_invisible_is_dropped_and_phrase_kept_when_visible() -> None:
    parsed = parse_reply(
        '{"target_visible": false, "mark": 2, "next_action": "turn_left"}', marks=(1, 2)
    )
    assert parsed.mark is None
    assert "mark dropped: target reported not visible" in parsed.notes
    text = (
        '{"target_visible": true, "mark": 0, "target_phrase": "open door  behind the sofa",'
        ' "next_action": "approach_target"}'
    )
    parsed = parse_reply(text, marks=(1, 2))
    assert parsed.mark is None and parsed.target_phrase == "open door behind the sofa"
    reply = parsed.to_reply(backend="openai:x")
    assert reply.target_phrase == "open door behind the sofa"


def test_read_mark_rejects_what_is_not_a_mark_number() -> None:
    for value in (-1, 1.5, True, "left door", {"id": 2}, float("nan")):
        assert read_mark(value) == ("unreadable", None)


def test_prompt_lists_marks_and_restricts_the_schema_to_their_ids() -> None:
    ctx = ReasonerContext(marks=_marks(), image_size=(200, 200))
    prompt = render_prompt("search", ctx)
    assert "mark 1: mirror, box [50, 100, 300, 750]" in prompt.user
    assert "mark 2: doorway" in prompt.user and "depth_beyond_m: 3.10" in prompt.user
    assert prompt.mark_ids == (1, 2)
    assert '"enum":[0,1,2,null]' in prompt.system
    plain = render_prompt("search", ReasonerContext())
    assert "none (no candidates were marked)" in plain.user
    assert plain.mark_ids == ()


def test_context_rejects_duplicate_mark_ids_and_non_marks() -> None:
    m = _marks()[0]
    with pytest.raises(ConfigError, match="unique"):
        ReasonerContext(marks=(m, m))
    with pytest.raises(ConfigError, match="Mark values"):
        ReasonerContext(marks=({"id": 1},))  # type: ignore[arg-type]


def test_mark_validates_its_fields() -> None:
    with pytest.raises(ValueError, match="kind"):
        Mark(1, "portal", (0, 0, 1, 1))
    with pytest.raises(ValueError, match=">= 1"):
        Mark(0, "doorway", (0, 0, 1, 1))
    with pytest.raises(ValueError, match="x0 < x1"):
        Mark(1, "doorway", (5, 0, 1, 1))
    m = _marks()[1]
    assert Mark.from_dict(json.loads(json.dumps(m.to_dict()))) == m


def test_draw_marks_outlines_each_box_in_its_colour_and_leaves_the_input_alone() -> None:
    rgb = np.full((200, 200, 3), 128, dtype=np.uint8)
    out = draw_marks(rgb, _marks())
    assert (rgb == 128).all()
    assert out.shape == rgb.shape and out.dtype == np.uint8
    # the right edge of mark 2's box carries mark 2's colour; far from any box nothing changed
    assert tuple(out[100, 150]) == MARK_COLOURS[1]
    assert tuple(out[100, 10]) == MARK_COLOURS[0]
    assert (out[180:, 170:] == 128).all()
    # the number tag is filled with the colour and holds dark text pixels
    tag = out[30:45, 100:115]
    assert (tag == MARK_COLOURS[1]).all(axis=-1).sum() > 20
    assert (tag.sum(axis=-1) < 100).sum() > 0
    assert (draw_marks(rgb, ()) == rgb).all()


def test_v1_reply_dicts_from_old_traces_stay_readable_and_v2_round_trips() -> None:
    v1 = {
        "type": "reasoner_reply",
        "step": 4,
        "target_visible": True,
        "target_box": [100.0, 200.0, 300.0, 900.0],
        "next_action": "approach_target",
        "reasoning": "door",
        "parse_ok": True,
        "parse_mode": "json",
        "raw_text": "{}",
        "prompt_id": "search@01234567",
        "latency_s": 0.2,
        "backend": "openai:m",
        "used_vlm": True,
        "error": None,
        "state": "search",
        "attempts": 1,
        "parse_notes": [],
        "requested_at_s": None,
        "responded_at_s": None,
        "attached": {},
        "api_version": "1",
    }
    old = Reply.from_dict(v1)
    assert old.mark is None and old.target_phrase is None and old.grounder_calls == 0
    assert old.target_box == (100.0, 200.0, 300.0, 900.0)
    new = Reply(
        True,
        None,
        A.APPROACH_TARGET,
        "m",
        True,
        "json",
        mark=2,
        target_phrase="door",
        tokens_in=10,
        tokens_out=3,
        grounder_calls=1,
    )
    d = json.loads(json.dumps(new.to_dict()))
    assert d["api_version"] == REASONER_API_VERSION == "2"
    assert Reply.from_dict(d) == new
    with pytest.raises(ValueError, match="api_version"):
        Reply.from_dict({**v1, "api_version": "99"})
