"""Hypothesis strategies for random skills, and a seeded numpy builder (shared by tests)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from rulebase import SRU, Gaussian, Skill, Variable

AWKWARD = [1e-300, -1e-300, 0.1 + 0.2, 5e-324, -0.0, 1.0 / 3.0, 123456.789, 1e-5]
KEYWORDS = [
    "rule",
    "skill",
    "stimulus",
    "response",
    "labels",
    "unit",
    "in",
    "IF",
    "then",
    "AND",
    "is",
    "G",
]

identifiers = st.one_of(
    st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,7}", fullmatch=True), st.sampled_from(KEYWORDS)
)
sru_names = st.one_of(
    st.from_regex(r"[A-Za-z_][A-Za-z0-9_.\-]{0,7}", fullmatch=True), st.sampled_from(KEYWORDS)
)
words = st.from_regex(r"[A-Za-z][A-Za-z0-9_\-]{0,6}", fullmatch=True)
means = st.one_of(st.floats(-1e6, 1e6, allow_nan=False), st.sampled_from(AWKWARD))
sigmas = st.one_of(st.floats(1e-100, 1e100), st.sampled_from([1e-100, 0.1 + 0.2, 1e100, 1.0 / 3.0]))
# units: anything the Variable accepts (no quotes, brackets, newlines), keywords and punctuation
units = st.one_of(
    st.sampled_from(
        [
            "",
            "m",
            "rad/s",
            "deg",
            "m s^-1",
            "#",
            "unit",
            "rule",
            "1",
            "a:b",
            "x=y",
            "(m)",
            " m",
            "%",
            "µm",
            "m\r",
        ]
    ),
    st.text(st.characters(blacklist_characters='"\n[]', blacklist_categories=("Cs",)), max_size=8),
)
descriptions = st.one_of(
    st.sampled_from(["", "the right wall", "turn {}", "# not a comment", "at {} speed"]),
    st.text(st.characters(blacklist_characters='"\n', blacklist_categories=("Cs",)), max_size=12),
)


@st.composite
def variables(draw, name):
    low = draw(st.one_of(st.floats(-1e6, 1e6, allow_nan=False), st.sampled_from(AWKWARD)))
    width = draw(st.one_of(st.floats(1e-3, 1e6), st.sampled_from([0.1 + 0.2, 1e-5])))
    high = low + width
    if not high > low:
        high = low + 1.0
    n = draw(st.integers(0, 4))
    labels_words = draw(st.lists(words, min_size=n, max_size=n, unique=True))
    values = sorted(draw(st.lists(means, min_size=n, max_size=n)))
    return Variable(
        name,
        low,
        high,
        draw(units),
        tuple(zip(labels_words, values, strict=True)),
        draw(descriptions),
    )


@st.composite
def skills(draw, max_srus=20):
    p = draw(st.integers(1, 4))
    q = draw(st.integers(1, 3))
    names = draw(st.lists(identifiers, min_size=p + q, max_size=p + q, unique=True))
    stimuli = tuple(draw(variables(n)) for n in names[:p])
    responses = tuple(draw(variables(n)) for n in names[p:])
    k = draw(st.integers(1, max_srus))
    rule_names = draw(st.lists(sru_names, min_size=k, max_size=k, unique=True))
    gauss = st.builds(Gaussian, means, sigmas)
    srus = tuple(
        SRU(tuple(draw(gauss) for _ in range(p)), tuple(draw(gauss) for _ in range(q)), n)
        for n in rule_names
    )
    return Skill(
        draw(sru_names),
        stimuli,
        responses,
        srus,
        and_op=draw(st.sampled_from(["min", "product"])),
        or_op=draw(st.sampled_from(["sum", "max"])),
    )


def random_skill(seed, p=3, q=2, k=12, and_op="min", or_op="sum", shared_terms=False):
    """A seeded skill on unit ranges; ``shared_terms`` draws consequents from a small pool."""
    rng = np.random.default_rng(seed)
    stimuli = tuple(Variable(f"x{i}", 0.0, 1.0) for i in range(p))
    responses = tuple(Variable(f"y{o}", -1.0, 1.0) for o in range(q))
    pool = [
        [Gaussian(float(rng.uniform(-1, 1)), float(rng.uniform(0.05, 0.5))) for _ in range(3)]
        for _ in range(q)
    ]
    srus = []
    for j in range(k):
        premise = tuple(
            Gaussian(float(rng.uniform(0, 1)), float(rng.uniform(0.1, 0.5))) for _ in range(p)
        )
        if shared_terms:
            consequent = tuple(pool[o][int(rng.integers(3))] for o in range(q))
        else:
            consequent = tuple(
                Gaussian(float(rng.uniform(-1, 1)), float(rng.uniform(0.05, 0.5))) for _ in range(q)
            )
        srus.append(SRU(premise, consequent, f"r{j}"))
    return Skill("random", stimuli, responses, tuple(srus), and_op=and_op, or_op=or_op)
