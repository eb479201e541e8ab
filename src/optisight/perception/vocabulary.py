"""The open vocabulary of the built-in grounders: which classes and labels a prompt names.

Door-like things (doorway, window, mirror, painting, closet door, glass) are matched by their
:class:`~optisight.types.SemanticClass`; furniture prompts by words in the object's label.
"""

from __future__ import annotations

from optisight.types import SemanticClass

_C = SemanticClass
OBJECT_CLASSES = frozenset({_C.FURNITURE, _C.OBSTACLE})
"""Classes that count as floor obstacles."""

# prompt -> semantic classes it names (door-like things are matched by class only).
_CLASS_SYNONYMS: dict[str, frozenset[SemanticClass]] = {
    **{
        p: frozenset({_C.DOORWAY})
        for p in (
            "door",
            "doorway",
            "exit",
            "opening",
            "door frame",
            "doorframe",
            "open door",
            "exit door",
            "door threshold",
            "threshold",
            "way out",
            "passage",
            "open doorway",
        )
    },
    **{p: frozenset({_C.WINDOW}) for p in ("window", "windows")},
    **{p: frozenset({_C.MIRROR}) for p in ("mirror", "reflection")},
    **{p: frozenset({_C.PAINTING}) for p in ("painting", "picture", "artwork", "poster")},
    **{
        p: frozenset({_C.CLOSET_DOOR})
        for p in ("closet door", "closed door", "closet", "cupboard door", "wardrobe door")
    },
    **{p: frozenset({_C.GLASS}) for p in ("glass", "glass pane", "glass wall", "glass partition")},
    "door painting": frozenset({_C.PAINTING}),
    "furniture": frozenset({_C.FURNITURE}),
    "obstacle": OBJECT_CLASSES,
    "obstacles": OBJECT_CLASSES,
    "wall": frozenset({_C.WALL}),
    "floor": frozenset({_C.FLOOR}),
}

# prompt -> words any of which must appear in an object's label (furniture/obstacles only).
_LABEL_SYNONYMS: dict[str, tuple[str, ...]] = {
    "chair": ("chair", "stool", "armchair"),
    "table": ("table", "desk"),
    "box": ("box", "crate", "carton", "cardboard"),
    "plant": ("plant",),
    "potted plant": ("plant",),
    "shelf": ("shelf", "shelves", "bookshelf", "bookcase"),
    "sofa": ("sofa", "couch"),
    "couch": ("sofa", "couch"),
    "bed": ("bed",),
    "wardrobe": ("wardrobe", "cabinet", "cupboard"),
    "cabinet": ("wardrobe", "cabinet", "cupboard"),
}


def prompt_classes(prompt: str) -> tuple[frozenset[SemanticClass], tuple[str, ...]]:
    """The semantic classes and object-label words an open-vocabulary prompt names.

    >>> sorted(c.value for c in prompt_classes("Open door")[0])
    ['doorway']
    >>> prompt_classes("potted plant")[1]
    ('plant',)
    """
    p = " ".join(prompt.lower().replace("_", " ").split())
    if p.endswith("s") and p not in _CLASS_SYNONYMS and p[:-1] in _CLASS_SYNONYMS:
        p = p[:-1]
    return _CLASS_SYNONYMS.get(p, frozenset()), _LABEL_SYNONYMS.get(p, ())


def label_matches(
    label: str,
    semantic_class: SemanticClass,
    prompt: str,
    classes: frozenset[SemanticClass],
    words: tuple[str, ...],
) -> bool:
    if classes:
        return semantic_class in classes
    label_words = set(label.lower().replace("_", " ").split())
    if words:
        return semantic_class in OBJECT_CLASSES and any(w in label_words for w in words)
    p = prompt.lower().strip()
    return label.lower() == p or (bool(p) and set(p.split()) <= label_words)


def is_door_prompt(prompt: str) -> bool:
    """True if the prompt asks for a passable doorway.

    >>> is_door_prompt("exit"), is_door_prompt("closet door")
    (True, False)
    """
    return _C.DOORWAY in prompt_classes(prompt)[0]


def is_obstacle_prompt(prompt: str) -> bool:
    """True if the prompt asks for furniture or a floor obstacle.

    >>> is_obstacle_prompt("potted plant"), is_obstacle_prompt("window")
    (True, False)
    """
    classes, words = prompt_classes(prompt)
    return bool(words) or bool(classes & OBJECT_CLASSES)
