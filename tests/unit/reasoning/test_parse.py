"""The tolerant reply parser: one table per mode, synonyms, boxes, allowed sets, fuzzing."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from optisight.reasoning.parse import MAX_PARSE_CHARS, parse_reply
from optisight.reasoning.schema import PARSE_MODES, NextAction, Reply
from optisight.reasoning.vocabulary import as_bool, match_action

A = NextAction

GOOD = {
    "target_visible": True,
    "target_box": [120, 200, 380, 950],
    "next_action": "approach_target",
    "reasoning": "An open doorway is on the left.",
}


# (text, mode, visible, box, action)
CASES = [
    # --- json
    (json.dumps(GOOD), "json", True, (120.0, 200.0, 380.0, 950.0), A.APPROACH_TARGET),
    (
        '  {"target_visible": false, "next_action": "turn_left", "reasoning": "wall"}  ',
        "json",
        False,
        None,
        A.TURN_LEFT,
    ),
    ('[{"door_visible": "yes", "command": "Move forward"}]', "json", True, None, A.GO_AHEAD),
    ('{"reply": {"visible": false, "action": "turn around"}}', "json", False, None, A.TURN_BACK),
    (
        '{"target_visible": true, "box": [0.1, 0.2, 0.3, 0.4]}',
        "json",
        True,
        (100.0, 200.0, 300.0, 400.0),
        A.APPROACH_TARGET,
    ),
    (
        '{"target_visible": true, "target_box": {"xmin": 10, "ymin": 20, "xmax": 30, "ymax": 40},'
        ' "next_action": "approach_target"}',
        "json",
        True,
        (10.0, 20.0, 30.0, 40.0),
        A.APPROACH_TARGET,
    ),
    (
        '{"target_visible": true, "bbox_2d": [[100, 100], [400, 800]], "next_action": "approach"}',
        "json",
        True,
        (100.0, 100.0, 400.0, 800.0),
        A.APPROACH_TARGET,
    ),
    # --- fenced_json
    (
        'Here you go:\n```json\n{"target_visible": false, "next_action": "scan_around",'
        ' "reasoning": "Only walls."}\n```\nThanks',
        "fenced_json",
        False,
        None,
        A.SCAN_AROUND,
    ),
    (
        "```\n{'target_visible': True, 'next_action': 'go_ahead',}\n```",
        "fenced_json",
        True,
        None,
        A.GO_AHEAD,
    ),
    # --- embedded_json
    (
        'I looked carefully. {"target_visible": false, "next_action": "turn_right", '
        '"reasoning": "A {weird} brace"} That is all.',
        "embedded_json",
        False,
        None,
        A.TURN_RIGHT,
    ),
    (
        "Answer: {target_visible: true, next_action: approach_target, target_box: [1,2,300,400]}",
        "key_value",
        True,
        (1.0, 2.0, 300.0, 400.0),
        A.APPROACH_TARGET,
    ),
    (
        "<think>Is there {a door}? hmm</think>\nResult {'target_visible': False, "
        "'next_action': 'turn_back', 'reasoning': None}",
        "embedded_json",
        False,
        None,
        A.TURN_BACK,
    ),
    # --- key_value
    (
        "target_visible: yes\nnext_action: turn left\nreasoning: the door is left",
        "key_value",
        True,
        None,
        A.TURN_LEFT,
    ),
    (
        "**Target visible**: No\n**Next action**: `turn_around`",
        "key_value",
        False,
        None,
        A.TURN_BACK,
    ),
    (
        "Observation: a corridor.\nGoal_Check: YES\n<box>(0.250,0.100),(0.500,0.900)</box>\n"
        "<cmd>Go Ahead</cmd>",
        "key_value",
        True,
        (250.0, 100.0, 500.0, 900.0),
        A.GO_AHEAD,
    ),
    (
        "door visible = true, box = [400, 100, 600, 900], action = approach the door",
        "key_value",
        True,
        (400.0, 100.0, 600.0, 900.0),
        A.APPROACH_TARGET,
    ),
    ("Goal_Check: NO\n<cmd>Turn 40 Degrees Right</cmd>", "key_value", False, None, A.TURN_RIGHT),
    (
        "<box>(100,200),(300,900)</box>",
        "key_value",
        True,
        (100.0, 200.0, 300.0, 900.0),
        A.APPROACH_TARGET,
    ),
    # --- yes_no
    ("Yes.", "yes_no", True, None, A.APPROACH_TARGET),
    ("NO", "yes_no", False, None, A.SCAN_AROUND),
    ("No, turn left.", "yes_no", False, None, A.TURN_LEFT),
    ("No door visible.", "yes_no", False, None, A.SCAN_AROUND),
    ("The exit is not visible.", "yes_no", False, None, A.SCAN_AROUND),
    ("Yes, the door is right there.", "yes_no", True, None, A.APPROACH_TARGET),
    ("Target found!", "yes_no", True, None, A.APPROACH_TARGET),
    ("Go ahead", "yes_no", False, None, A.GO_AHEAD),
    ("Move forward.", "yes_no", False, None, A.GO_AHEAD),
    ("turn around", "yes_no", False, None, A.TURN_BACK),
    ("Task completed.", "yes_no", False, None, A.STOP),
    ("done", "yes_no", False, None, A.STOP),
    ("Turn 90 degrees right", "yes_no", False, None, A.TURN_RIGHT),
    ("SCAN_AROUND", "yes_no", False, None, A.SCAN_AROUND),
]


@pytest.mark.parametrize(("text", "mode", "visible", "box", "action"), CASES)
def test_parse_modes(
    text: str,
    mode: str,
    visible: bool,
    box: tuple[float, float, float, float] | None,
    action: NextAction,
) -> None:
    r = parse_reply(text)
    assert (r.parse_mode, r.target_visible, r.target_box, r.next_action) == (
        mode,
        visible,
        box,
        action,
    ), r.notes
    assert r.parse_ok


@pytest.mark.parametrize(
    "text",
    [
        "",
        "   \n ",
        "I am a banana.",
        "{{{{",
        '{"foo": 1}',
        '{"next_action": "fly to the moon"}',
        "The room has a bed, a lamp and a wardrobe, and the walls are painted a pale shade of "
        "blue with a small window high up near the ceiling that lets in a bit of light.",
        "Turn left, then go ahead.",
        "[" * 5000,
        '"' * 100,
        "\x00\x01\x02",
    ],
)
def test_unparseable_text_gives_the_defined_fallback(text: str) -> None:
    r = parse_reply(text, fallback_action=A.TURN_RIGHT)
    assert (r.parse_ok, r.parse_mode, r.next_action, r.target_visible, r.target_box) == (
        False,
        "fallback",
        A.TURN_RIGHT,
        False,
        None,
    )
    assert r.notes


def test_default_fallback_is_scan_around() -> None:
    assert parse_reply("xyz").next_action is A.SCAN_AROUND


def test_action_outside_allowed_set_becomes_fallback() -> None:
    text = '{"target_visible": false, "next_action": "stop", "reasoning": "done"}'
    r = parse_reply(text, allowed=[A.SCAN_AROUND, A.TURN_LEFT], fallback_action=A.SCAN_AROUND)
    assert (r.parse_ok, r.parse_mode, r.next_action) == (False, "json", A.SCAN_AROUND)
    assert any("not allowed" in n for n in r.notes)
    assert parse_reply(text, allowed=["stop"]).next_action is A.STOP


def test_pixel_boxes_need_the_image_size() -> None:
    text = '{"target_visible": true, "target_box": [224, 0, 448, 1344], "next_action": "approach"}'
    rejected = parse_reply(text)
    assert rejected.target_box is None and rejected.target_visible
    assert any("box unusable" in n for n in rejected.notes)
    scaled = parse_reply(text, image_size=(448, 1344))
    assert scaled.target_box == (500.0, 0.0, 1000.0, 1000.0)


@pytest.mark.parametrize(
    ("box", "expected"),
    [
        ([300, 900, 100, 200], (100.0, 200.0, 300.0, 900.0)),  # corners swapped
        ([-20, 0, 1000, 1000.0000001], (0.0, 0.0, 1000.0, 1000.0)),  # clipped
        ([100, 100, 100, 500], None),  # zero width
        ([1, 2, 3], None),
        (["a", 1, 2, 3], None),
        ([True, 0, 1, 1], None),
        ("[10, 20, 30, 40]", (10.0, 20.0, 30.0, 40.0)),
        (None, None),
    ],
)
def test_box_validation(box: object, expected: tuple[float, ...] | None) -> None:
    r = parse_reply(json.dumps({"target_visible": True, "target_box": box, "next_action": "stop"}))
    assert r.target_box == expected
    assert r.parse_ok and r.next_action is A.STOP


def test_box_dropped_when_target_not_visible() -> None:
    r = parse_reply('{"target_visible": false, "box": [1, 2, 3, 4], "next_action": "turn_left"}')
    assert r.target_box is None and not r.target_visible
    assert any("box dropped" in n for n in r.notes)


def test_reasoning_is_one_short_line() -> None:
    long = "word " * 200
    r = parse_reply(json.dumps({**GOOD, "reasoning": "line one\n\nline two " + long}))
    assert "\n" not in r.reasoning and r.reasoning.startswith("line one line two")
    assert len(r.reasoning) <= 200


def test_only_the_first_chars_are_read() -> None:
    r = parse_reply("x" * (MAX_PARSE_CHARS + 10) + json.dumps(GOOD))
    assert not r.parse_ok


def test_parsed_reply_becomes_a_reply() -> None:
    reply = parse_reply(json.dumps(GOOD)).to_reply(raw_text="t", backend="openai:m", used_vlm=True)
    assert isinstance(reply, Reply)
    d = reply.to_dict()
    assert d["next_action"] == "approach_target" and d["target_box"] == [120.0, 200.0, 380.0, 950.0]
    assert json.loads(json.dumps(d)) == d


@pytest.mark.parametrize(
    ("phrase", "expected"),
    [
        ("go ahead", A.GO_AHEAD),
        ("forward", A.GO_AHEAD),
        ("Move Forward", A.GO_AHEAD),
        ("go_ahead", A.GO_AHEAD),
        ("turn around", A.TURN_BACK),
        ("turn 180 degrees", A.TURN_BACK),
        ("rotate 30 degrees to the left", A.TURN_LEFT),
        ("target found", A.APPROACH_TARGET),
        ("door visible", A.APPROACH_TARGET),
        ("task completed", A.STOP),
        ("done", A.STOP),
        ("look around", A.SCAN_AROUND),
        ("turn left and go ahead", None),
        ("dance", None),
        ("", None),
        (42, None),
    ],
)
def test_action_synonyms(phrase: object, expected: NextAction | None) -> None:
    assert match_action(phrase) is expected


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (True, True),
        ("YES", True),
        ("visible", True),
        (1, True),
        ("no", False),
        ("false", False),
        ("not visible", False),
        (0, False),
        ("maybe", None),
        (None, None),
        (2, None),
    ],
)
def test_yes_no_values(value: object, expected: bool | None) -> None:
    assert as_bool(value) is expected


def _check_invariants(text: str) -> None:
    r = parse_reply(text)
    assert isinstance(r.next_action, NextAction)
    assert r.parse_mode in PARSE_MODES
    assert (r.parse_mode == "fallback") <= (not r.parse_ok)
    if r.target_box is not None:
        x0, y0, x1, y1 = r.target_box
        assert 0.0 <= x0 < x1 <= 1000.0 and 0.0 <= y0 < y1 <= 1000.0
        assert r.target_visible
    assert len(r.reasoning) <= 200
    r.to_reply(raw_text=text)  # the fields always make a valid Reply


@settings(max_examples=300, deadline=None)
@given(st.text())
def test_fuzz_any_text_never_raises(text: str) -> None:
    _check_invariants(text)


_json_values = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=True) | st.integers() | st.text(max_size=20),
    lambda children: (
        st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=10), children, max_size=5)
    ),
    max_leaves=20,
)
_keys = st.sampled_from(
    [
        "target_visible",
        "next_action",
        "target_box",
        "reasoning",
        "box",
        "action",
        "visible",
        "Goal_Check",
        "cmd",
        "junk",
    ]
)
_action_words = st.sampled_from(
    [a.value for a in NextAction] + ["turn left", "Go Ahead", "fly", "", "turn 720 degrees"]
)


@st.composite
def near_json(draw: st.DrawFn) -> str:
    """JSON-ish replies: valid objects, then damaged (truncated, quotes swapped, wrapped)."""
    obj = draw(st.dictionaries(_keys, _json_values | _action_words, max_size=5))
    text = json.dumps(obj)
    damage = draw(st.sampled_from(["none", "truncate", "single", "fence", "prose", "trailing"]))
    if damage == "truncate" and text:
        text = text[: draw(st.integers(0, len(text)))]
    elif damage == "single":
        text = text.replace('"', "'")
    elif damage == "fence":
        text = f"```json\n{text}\n```"
    elif damage == "prose":
        text = draw(st.text(max_size=30)) + text + draw(st.text(max_size=30))
    elif damage == "trailing":
        text = text[:-1] + ",}" if text.endswith("}") else text
    return text


@settings(max_examples=300, deadline=None)
@given(near_json())
def test_fuzz_near_json_never_raises(text: str) -> None:
    _check_invariants(text)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(_keys, _action_words | st.text(max_size=15)), max_size=6))
def test_fuzz_key_value_lines_never_raise(pairs: list[tuple[str, str]]) -> None:
    _check_invariants("\n".join(f"{k}: {v}" for k, v in pairs))


def test_box_units_force_one_reading() -> None:
    text = '{"target_visible": true, "target_box": [224, 0, 448, 336], "next_action": "approach"}'
    assert parse_reply(text).target_box == (224.0, 0.0, 448.0, 336.0)  # auto: read as 0-1000
    px = parse_reply(text, image_size=(448, 336), box_units="pixels")
    assert px.target_box == (500.0, 0.0, 1000.0, 1000.0)
    assert parse_reply(text, box_units="pixels").target_box is None  # pixels need the size
    frac = '{"target_visible": true, "box": [0, 0, 1, 1], "next_action": "approach"}'
    assert parse_reply(frac, box_units="norm1000").target_box == (0.0, 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="box_units"):
        parse_reply(text, box_units="inches")
