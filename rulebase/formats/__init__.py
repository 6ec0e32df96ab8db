"""One module per skill file format, each with ``dumps(skill) -> str`` and ``loads(text) -> Skill``.

=================================  ============  ==============================================
module                             load / save   what
=================================  ============  ==============================================
:mod:`rulebase.formats.rules`      both          ``.rules``, the text a person reads
                                                 (:mod:`rulebase.text`); exact round trip
:mod:`rulebase.formats.json`       both          ``.json``, ``{"format": "fuzzy-skills.skill",
                                                 "version": 1, ...}``, validated on load;
                                                 exact round trip
:mod:`rulebase.formats.fll`        both          ``.fll``, fuzzylite's FuzzyLite Language; a
                                                 Takagi-Sugeno engine that reproduces
                                                 :meth:`Skill.act` in pyfuzzylite
:mod:`rulebase.formats.fcl`        save          ``.fcl``, IEC 61131-7 Fuzzy Control Language
:mod:`rulebase.formats.tex`        save          ``.tex``, LaTeX of each response as a sympy
                                                 expression built from the numbers
=================================  ============  ==============================================

The ``loads`` of an export-only format raises ``ValueError``.  :mod:`rulebase.io` maps file
suffixes to these modules (``load_skill``/``save_skill``).
"""

from __future__ import annotations

from typing import NoReturn

__all__ = ["refuse_export_only"]


def refuse_export_only(suffix: str) -> NoReturn:
    """Raise the ``ValueError`` of an export-only format's ``loads`` (``".fcl"``, ``".tex"``)."""
    raise ValueError(
        "load_skill: expected a file to read back (.rules, .json, .fll), but "
        f"{suffix} is an export-only format"
    )
