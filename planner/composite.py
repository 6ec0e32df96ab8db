"""The synthesized skill of an SOS run as a value: :class:`CompositeSkill`.

A composite skill holds what :func:`planner.sos.synthesize` learned and what it takes to
run it: the learned skills it sequences (:class:`rulebase.Skill`), the new SRUs (one skill
over the environment's stimuli, or None), the states the policy is defined over (a uniform
grid of cells, or the skills' SRUs), and the switching policy: per state visited, the
learned ``Q(s, m)`` of each option.  Running it greedily (:meth:`CompositeSkill.policy_for`,
:meth:`CompositeSkill.run`) executes in each decision state the applicable option of
largest ``Q`` (first on ties; states never visited and options never taken there have
:attr:`CompositeSkill.q_init`), the new SRU of a state where one was recorded being an
option there, and keeps that option until the state changes (after at least
``min_segment_steps`` control steps) or ``max_segment_steps`` have passed.

Files
-----
Text (``.composite``): a header, the skills as ``.rules`` blocks (``begin skill`` ...
``end skill``), the new SRUs' states, and the policy, one line per state::

    composite obstacle_pass
    states grid obstacle_distance 8 0.0 4.0; obstacle_heading 8 -3.14 3.14
    applicable all
    segment 1 50
    q_init 0.01
    options hallway circle
    new_skill new_srus
    begin skill
    skill hallway (and=min, or=sum)
    ...
    end skill
    new new1 IN grid/3,4
    IN grid/3,4 USE new_srus Q hallway=-50.0 circle=-25.0 new_srus=0.0

``states sru`` takes the skills' SRUs as states; ``applicable all`` makes every skill
applicable everywhere, ``applicable owner`` only where it owns the state's SRU, and
``applicable 0.5`` also where its strongest SRU fires at least 0.5; ``keep_option yes``
(optional) keeps the running skill on ties; ``bind_new_srus yes`` (optional) runs a state's
new SRU wherever it has one, the learned skills not being options there.  The skill blocks
are the options, then the new skill (``new_skill none``: no new SRUs).  Numbers are written
with ``repr``, so a file read back gives an equal value.  JSON (``.composite.json``): the
same content in one object with ``"format": "fuzzy-skills-composite"``.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import pairwise, product
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rulebase.errors import FormatError, RuleSyntaxError
from rulebase.files import check_output, write_text
from rulebase.formats import json as skill_json
from rulebase.formats import rules as skill_rules
from rulebase.graph import SkillGraph
from rulebase.sets import Variable
from rulebase.skill import Skill
from rulebase.types import FloatArray

if TYPE_CHECKING:
    from .sos import SOSResult

__all__ = ["FORMAT", "VERSION", "CompositePolicy", "CompositeSkill", "compress_decisions",
           "count_switches", "is_composite_path", "load_composite", "save_composite"]

FORMAT = "fuzzy-skills-composite"
VERSION = 1
_TEXT_SUFFIX = ".composite"
_JSON_SUFFIX = ".composite.json"


def _grid_cells(grid: Sequence[tuple[Any, ...]]) -> tuple[str, ...]:
    return tuple("grid/" + ",".join(map(str, c))
                 for c in product(*(range(int(e[1])) for e in grid)))


def compress_decisions(decisions: Sequence[str]) -> str:
    """The options of successive decisions, runs merged: ``"hallway -> circle x 12"``."""
    runs: list[list[Any]] = []
    for name in decisions:
        if runs and runs[-1][0] == name:
            runs[-1][1] += 1
        else:
            runs.append([name, 1])
    return " -> ".join(n if k == 1 else f"{n} x {k}" for n, k in runs)


def count_switches(decisions: Sequence[str]) -> int:
    """How often a decision took another option than the one before it."""
    return sum(a != b for a, b in pairwise(decisions))


@dataclass(frozen=True, eq=False)
class CompositeSkill:
    """A synthesized skill: learned skills, new SRUs and the switching policy over states.

    Parameters
    ----------
    name : str
    skills : tuple of Skill
        The learned skills, in option order.
    new_skill : Skill or None
        The new SRUs, over the environment's stimuli and responses.
    new_states : Mapping of str to str
        The state of each new SRU: ``{sru name: state id}``.
    policy : Mapping of str to Mapping of str to float
        ``{state id: {option name: Q}}`` for the states visited; options are the skills'
        names and the new skill's.
    state_grid : tuple of (str, int, float or None, float or None), or None
        The grid of :class:`planner.sos.SOSParams`; None: the states are the skills' SRUs.
    applicable_firing : float or None
        As :class:`planner.sos.SOSParams`.
    min_segment_steps, max_segment_steps : int
        As :class:`planner.sos.SOSParams`.
    q_init : float
        ``Q`` of an option never taken in a state.
    keep_option : bool
        As :class:`planner.sos.SOSParams`: on ties the running learned skill keeps control.
    bind_new_srus : bool
        As :class:`planner.sos.SOSParams`: in a state with a new SRU, that SRU acts, and the
        learned skills are not options there.
    """

    name: str
    skills: tuple[Skill, ...]
    new_skill: Skill | None
    new_states: Mapping[str, str]
    policy: Mapping[str, Mapping[str, float]]
    state_grid: tuple[tuple[Any, ...], ...] | None = None
    applicable_firing: float | None = None
    min_segment_steps: int = 1
    max_segment_steps: int = 50
    q_init: float = 0.01
    keep_option: bool = False
    bind_new_srus: bool = False

    @classmethod
    def from_result(cls, result: SOSResult, name: str = "composite",
                    values: str = "final") -> CompositeSkill:
        """The synthesized skill (S12) of one SOS run: the learned skills, the new SRUs and
        the policy.

        The policy holds ``Q(s, m)`` of every option taken in each visited state, and of
        the new SRU's option in the states with a new SRU (a singular state still without
        one is left to the learned skills).  ``values="final"`` takes the values at the end
        of the run (:attr:`~planner.sos.SOSResult.q`); ``"pass"`` the values the last
        passing trial started with (:attr:`~planner.sos.SOSResult.q_pass`; the new SRUs'
        option keeps its final value), the policy that passed; ``"checked"`` the values the
        greedy check confirmed if the run stopped on a confirmed pass
        (:attr:`~planner.sos.SOSResult.confirmed`; the final values, or those of ``"pass"``
        as :attr:`~planner.sos.SOSParams.confirm_values` says), else those of ``"pass"``.
        """
        from .sos import pass_values, policy_rows

        if values not in ("final", "pass", "checked"):
            raise ValueError(f"values: expected 'final' or 'pass', or 'checked', but got "
                             f"{values!r}")
        if values == "checked":
            values = result.params.confirm_values if result.confirmed else "pass"
        q = result.q
        if values == "pass":
            if result.q_pass is None:
                raise ValueError("values='pass': expected a run with a passing trial, "
                                 "but no trial passed")
            q = pass_values(result.q_pass, result.q)

        new = result.new_skill
        names = result.option_nodes()
        rows = policy_rows(result.states, result.options, q, result.visits, result.new_states,
                           result.params.bind_new_srus)
        policy = {result.states[s]: {names[o]: float(q[s, o]) for o in opts}
                  for s, opts in rows.items()}
        new_states = {} if new is None else {
            sru.name: result.states[s] for sru, s in zip(new.srus, result.new_states, strict=True)}
        p = result.params
        return cls(name, result.skills, new, new_states, policy, p.state_grid,
                              p.applicable_firing, p.min_segment_steps, p.max_segment_steps,
                              p.q_init, p.keep_option, p.bind_new_srus)

    def __post_init__(self) -> None:
        from .sos import SOSParams  # the parameters' checks (grid, firing, segments)

        if not isinstance(self.name, str) or not self.name or any(c.isspace()
                                                                 for c in self.name):
            raise ValueError(f"CompositeSkill name: expected a word, but got {self.name!r}")
        skills = tuple(self.skills)
        if not skills or not all(isinstance(s, Skill) for s in skills):
            raise TypeError(f"CompositeSkill skills: expected rulebase.Skill objects, "
                            f"but got {self.skills!r}")
        object.__setattr__(self, "skills", skills)
        if self.new_skill is not None and not isinstance(self.new_skill, Skill):
            raise TypeError(f"CompositeSkill new_skill: expected a Skill or None, "
                            f"but got {self.new_skill!r}")
        names = self.options
        if len(set(names)) != len(names):
            raise ValueError(f"CompositeSkill: expected unique option names, but got {names}")
        params = SOSParams(state_grid=self.state_grid, applicable_firing=self.applicable_firing,
                           min_segment_steps=self.min_segment_steps,
                           max_segment_steps=self.max_segment_steps)
        object.__setattr__(self, "state_grid", params.state_grid)
        if not isinstance(self.q_init, (int, float)) or isinstance(self.q_init, bool) \
                or not math.isfinite(self.q_init):
            raise ValueError(f"CompositeSkill q_init: expected a finite number, "
                             f"but got {self.q_init!r}")
        object.__setattr__(self, "q_init", float(self.q_init))
        for flag in ("keep_option", "bind_new_srus"):
            if not isinstance(getattr(self, flag), bool):
                raise TypeError(f"CompositeSkill {flag}: expected a bool, but got "
                                f"{getattr(self, flag)!r}")
        states = set(self.state_ids())
        policy: dict[str, dict[str, float]] = {}
        for s, row in dict(self.policy).items():
            if s not in states:
                raise ValueError(f"CompositeSkill policy: expected states of the skill, "
                                 f"but got {s!r}")
            out = {}
            for o, q in dict(row).items():
                if o not in names:
                    raise ValueError(f"CompositeSkill policy: expected options among {names}, "
                                     f"but got {o!r} in state {s!r}")
                if isinstance(q, bool) or not isinstance(q, (int, float, np.floating)) \
                        or not math.isfinite(q):
                    raise ValueError(f"CompositeSkill policy: expected a finite Q, but got "
                                     f"{q!r} for {o!r} in state {s!r}")
                out[o] = float(q)
            policy[s] = out
        object.__setattr__(self, "policy", policy)
        srus = () if self.new_skill is None else tuple(s.name for s in self.new_skill.srus)
        new_states = dict(self.new_states)
        if set(new_states) != set(srus):
            raise ValueError(f"CompositeSkill new_states: expected one state per new SRU "
                             f"{list(srus)}, but got {sorted(new_states)}")
        for sru, s in new_states.items():
            if s not in states:
                raise ValueError(f"CompositeSkill new_states: expected a state of the skill, "
                                 f"but got {s!r} for {sru!r}")
        if len(set(new_states.values())) != len(new_states):
            raise ValueError("CompositeSkill new_states: expected one new SRU per state, "
                             f"but got {new_states}")
        object.__setattr__(self, "new_states", {k: new_states[k] for k in srus})

    # ------------------------------------------------------------------ queries
    @property
    def options(self) -> tuple[str, ...]:
        """The options: the learned skills' names, then the new skill's (if any)."""
        names = tuple(s.name for s in self.skills)
        return names if self.new_skill is None else (*names, self.new_skill.name)

    def state_ids(self) -> tuple[str, ...]:
        """Every state the policy can be in (grid cells, or the skills' SRU node ids)."""
        if self.state_grid is not None:
            return _grid_cells(self.state_grid)
        return SkillGraph.from_skills(*self.skills).pool()

    def greedy(self) -> dict[str, str]:
        """The option of largest ``Q`` per state of the policy (first on ties)."""
        return {s: max(row, key=lambda o: (row[o], -self.options.index(o)))
                for s, row in self.policy.items() if row}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CompositeSkill):
            return NotImplemented
        return self.to_document() == other.to_document()

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------ running
    def policy_for(self, env: Any, stimulus_names: Sequence[str] | None = None
                   ) -> CompositePolicy:
        """A greedy controller of ``env`` (``obs -> action``, with :attr:`active_skill`)."""
        return CompositePolicy(self, env, stimulus_names)

    def run(self, env: Any, *, seed: int | None = None, options: dict[str, Any] | None = None,
            max_steps: int | None = None, stimulus_names: Sequence[str] | None = None
            ) -> tuple[str, int, tuple[str, ...]]:
        """One greedy episode: ``(outcome, steps, option of each decision)``."""
        from .binding import episode_outcome

        pol = self.policy_for(env, stimulus_names)
        pol.reset()
        obs, _ = env.reset(seed=seed, options=options)
        n = 0
        while True:
            obs, _, terminated, truncated, info = env.step(pol(obs))
            n += 1
            if terminated or truncated or (max_steps is not None and n >= max_steps):
                break
        outcome = episode_outcome(bool(terminated), info) if (terminated or truncated) \
            else "timeout"
        return outcome, n, tuple(pol.decisions)

    # ------------------------------------------------------------------ the graph
    def graph(self, stimuli: Sequence[Variable] | None = None) -> SkillGraph:
        """The skill graph of the synthesized skill (:func:`planner.sos.policy_graph`, as
        :attr:`planner.sos.SOSResult.graph` of the run it came from, without the run's
        counts): the skills and the new skill, the states as nodes (grid cells as ``state``
        nodes with their bounds, or the skills' SRU nodes), ``transition`` edges state ->
        option (``q``, ``role="policy"``, ``greedy``) and new SRU -> its state.

        ``stimuli``: the variables whose ranges bound the grid's entries without bounds
        (default: the new skill's stimuli, which are the environment's, else the skills').
        """
        from .sos import SOSMachine, policy_graph, state_nodes

        if stimuli is None:
            stimuli = [] if self.new_skill is None else list(self.new_skill.stimuli)
            stimuli += [v for sk in self.skills for v in sk.stimuli]
        # the states in the machine's order: the rows of its Q-table
        skills = SkillGraph.from_skills(*self.skills)
        states = (SOSMachine.pool_states(skills) if self.state_grid is None
                  else self.state_ids())
        base = skills.with_states(state_nodes(states, self.state_grid, stimuli))
        opts = self.options
        rows = {s: {o: (row[o], {}) for o in sorted(row, key=opts.index)}
                for s, row in self.policy.items()}
        born = {sru: (s, {}) for sru, s in self.new_states.items()}
        return policy_graph(base, rows, self.new_skill, born)

    # ------------------------------------------------------------------ text
    def to_text(self) -> str:
        """The readable text form (the module docstring)."""
        lines = ["# fuzzy-skills composite skill: learned skills sequenced by SOS, new SRUs "
                 "as rules, the policy as IN <state> USE <option> lines",
                 f"composite {self.name}"]
        if self.state_grid is None:
            lines.append("states sru")
        else:
            parts = []
            for name, bins, lo, hi in self.state_grid:
                parts.append(f"{name} {bins}" + ("" if lo is None else f" {lo!r} {hi!r}"))
            lines.append("states grid " + "; ".join(parts))
        af = self.applicable_firing
        lines.append("applicable " + ("all" if af is None and self.state_grid is not None
                                      else "owner" if af is None else repr(af)))
        lines.append(f"segment {self.min_segment_steps} {self.max_segment_steps}")
        lines.append(f"q_init {self.q_init!r}")
        if self.keep_option:
            lines.append("keep_option yes")
        if self.bind_new_srus:
            lines.append("bind_new_srus yes")
        lines.append("options " + " ".join(sk.name for sk in self.skills))
        lines.append("new_skill " + ("none" if self.new_skill is None else self.new_skill.name))
        for sk in (*self.skills, *(() if self.new_skill is None else (self.new_skill,))):
            lines.append("begin skill")
            lines.extend(skill_rules.dumps(sk).rstrip("\n").split("\n"))
            lines.append("end skill")
        for sru, s in self.new_states.items():
            lines.append(f"new {sru} IN {s}")
        greedy = self.greedy()
        for s, row in self.policy.items():
            qs = " ".join(f"{o}={q!r}" for o, q in row.items())
            lines.append(f"IN {s} USE {greedy.get(s, '-')} Q {qs}")
        return "\n".join(lines) + "\n"

    @classmethod
    def from_text(cls, text: str) -> CompositeSkill:
        """Read :meth:`to_text`'s form; ``RuleSyntaxError`` with the line on bad text."""
        return _parse_text(text)

    # ------------------------------------------------------------------ JSON
    def to_document(self) -> dict[str, Any]:
        """The JSON document (a dict of JSON types)."""
        return {
            "format": FORMAT, "version": VERSION, "name": self.name,
            "skills": [skill_json.to_document(s) for s in self.skills],
            "new_skill": None if self.new_skill is None
            else skill_json.to_document(self.new_skill),
            "new_states": dict(self.new_states),
            "state_grid": None if self.state_grid is None
            else [list(e) for e in self.state_grid],
            "applicable_firing": self.applicable_firing,
            "min_segment_steps": self.min_segment_steps,
            "max_segment_steps": self.max_segment_steps,
            "q_init": self.q_init,
            "keep_option": self.keep_option,
            "bind_new_srus": self.bind_new_srus,
            "policy": {s: dict(row) for s, row in self.policy.items()},
        }

    @classmethod
    def from_document(cls, obj: Any) -> CompositeSkill:
        """Build from :meth:`to_document`'s form; ``FormatError`` naming what is wrong."""
        if not isinstance(obj, dict):
            raise FormatError(f'expected a JSON object with "format": {FORMAT!r}, '
                              f"but got {type(obj).__name__}")
        if obj.get("format") != FORMAT:
            raise FormatError(f'expected "format": {FORMAT!r}, but got {obj.get("format")!r}')
        if obj.get("version") != VERSION or isinstance(obj.get("version"), bool):
            raise FormatError(f'expected "version": {VERSION}, but got {obj.get("version")!r}')
        need = {"name": str, "skills": list, "new_states": dict, "policy": dict,
                "min_segment_steps": int, "max_segment_steps": int, "q_init": (int, float)}
        for k, t in need.items():
            if k not in obj:
                raise FormatError(f"expected the key {k!r}, but it is missing")
            if not isinstance(obj[k], t) or isinstance(obj[k], bool):
                raise FormatError(f"{k}: expected {getattr(t, '__name__', 'a number')}, "
                                  f"but got {obj[k]!r}")
        skills = []
        for i, d in enumerate(obj["skills"]):
            try:
                skills.append(skill_json.from_document(d))
            except FormatError as exc:
                raise FormatError(f"skills[{i}]: {exc}") from None
        new = obj.get("new_skill")
        try:
            new_skill = None if new is None else skill_json.from_document(new)
        except FormatError as exc:
            raise FormatError(f"new_skill: {exc}") from None
        grid = obj.get("state_grid")
        if grid is not None and not (isinstance(grid, list)
                                     and all(isinstance(e, list) for e in grid)):
            raise FormatError(f"state_grid: expected null or a list of lists, but got {grid!r}")
        for s, row in obj["policy"].items():
            if not isinstance(row, dict):
                raise FormatError(f"policy[{s!r}]: expected an object, but got {row!r}")
        try:
            return cls(obj["name"], tuple(skills), new_skill, obj["new_states"],
                       obj["policy"], None if grid is None else tuple(tuple(e) for e in grid),
                       obj.get("applicable_firing"), obj["min_segment_steps"],
                       obj["max_segment_steps"], obj["q_init"],
                       obj.get("keep_option", False), obj.get("bind_new_srus", False))
        except (ValueError, TypeError) as exc:
            raise FormatError(f"invalid composite skill: {exc}") from None

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> Path:
        """Write to ``path``: ``.composite.json`` as JSON, ``.composite`` as text."""
        return save_composite(self, path)

    @classmethod
    def load(cls, path: str | Path) -> CompositeSkill:
        """Read a ``.composite`` or ``.composite.json`` file."""
        return load_composite(path)


def _kind_of(path: Path, what: str) -> str:
    name = path.name.lower()
    if name.endswith(_JSON_SUFFIX):
        return "json"
    if name.endswith(_TEXT_SUFFIX):
        return "text"
    raise ValueError(f"{what}: expected a file name ending in {_TEXT_SUFFIX} or {_JSON_SUFFIX}, "
                     f"but got {str(path)!r}")


def is_composite_path(path: str | Path) -> bool:
    """Whether ``path`` names a composite skill file by its suffix."""
    name = Path(path).name.lower()
    return name.endswith(_JSON_SUFFIX) or name.endswith(_TEXT_SUFFIX)


def save_composite(skill: CompositeSkill, path: str | Path) -> Path:
    """Write ``skill`` whole or not at all (:func:`rulebase.files.write_text`)."""
    path = Path(path)
    kind = _kind_of(path, "save_composite")
    if not isinstance(skill, CompositeSkill):
        raise TypeError(f"save_composite: expected a CompositeSkill, but got "
                        f"{type(skill).__name__}")
    check_output(path, (_TEXT_SUFFIX, ".json"), "save_composite")
    text = (json.dumps(skill.to_document(), indent=1) + "\n") if kind == "json" \
        else skill.to_text()
    write_text(path, text)
    return path


def load_composite(path: str | Path) -> CompositeSkill:
    """Read a composite skill; errors start with the path (``RuleSyntaxError`` with its
    line for text, ``FormatError`` for JSON and non-UTF-8 files)."""
    path = Path(path)
    kind = _kind_of(path, "load_composite")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FormatError(f"{path}: expected UTF-8 text, but got {exc.reason} "
                          f"at byte {exc.start}") from None
    if kind == "json":
        try:
            obj = json.loads(text, parse_constant=_reject_constant)
        except json.JSONDecodeError as exc:
            raise FormatError(f"{path}: expected JSON, but got {exc.msg} at line {exc.lineno}, "
                              f"column {exc.colno}") from None
        except FormatError as exc:
            raise FormatError(f"{path}: {exc}") from None
        except RecursionError:
            raise FormatError(f"{path}: expected JSON nested less deeply") from None
        try:
            return CompositeSkill.from_document(obj)
        except FormatError as exc:
            raise FormatError(f"{path}: {exc}") from None
    try:
        return _parse_text(text)
    except RuleSyntaxError as exc:
        raise RuleSyntaxError(f"{path}: {exc.msg}", exc.line, exc.column, exc.text) from None


def _reject_constant(literal: str) -> float:
    raise FormatError(f"expected finite numbers, but got {literal}")


_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")


def _num(tok: str, ln: int, raw: str, what: str) -> float:
    if not _NUMBER.match(tok):
        raise RuleSyntaxError(f"expected a number for {what}, but got {tok!r}", ln,
                              raw.find(tok) + 1, raw)
    v = float(tok)
    if not math.isfinite(v):
        raise RuleSyntaxError(f"expected a finite number for {what}, but got {tok!r}", ln,
                              raw.find(tok) + 1, raw)
    return v


def _int(tok: str, ln: int, raw: str, what: str) -> int:
    if not (tok.isascii() and tok.isdigit()):
        raise RuleSyntaxError(f"expected an integer for {what}, but got {tok!r}", ln,
                              raw.find(tok) + 1, raw)
    return int(tok)


def _parse_text(text: str) -> CompositeSkill:
    if not isinstance(text, str):
        raise TypeError(f"composite text: expected a str, but got {type(text).__name__}")
    lines = text.split("\n")
    head: dict[str, Any] = {}
    skills: list[Skill] = []
    new_states: dict[str, str] = {}
    policy: dict[str, dict[str, float]] = {}
    i = 0
    while i < len(lines):
        raw = lines[i]
        ln = i + 1
        s = raw.strip()
        i += 1
        if not s or s.startswith("#"):
            continue
        word, _, rest = s.partition(" ")
        rest = rest.strip()
        if word == "begin":
            if rest != "skill":
                raise RuleSyntaxError(f"expected 'begin skill', but got {s!r}", ln, 1, raw)
            start = i
            while i < len(lines) and lines[i].strip() != "end skill":
                i += 1
            if i == len(lines):
                raise RuleSyntaxError("expected 'end skill' for this block, but the text ended",
                                      ln, 1, raw)
            try:
                skills.append(skill_rules.loads("\n".join(lines[start:i])))
            except RuleSyntaxError as exc:
                raise RuleSyntaxError(exc.msg, exc.line + start, exc.column, exc.text) from None
            i += 1
        elif word in ("composite", "states", "applicable", "segment", "q_init", "options",
                      "new_skill", "keep_option", "bind_new_srus"):
            if word in head:
                raise RuleSyntaxError(f"expected one {word!r} line, but got another", ln, 1, raw)
            if not rest:
                raise RuleSyntaxError(f"expected a value after {word!r}, but got none", ln,
                                      len(raw) + 1, raw)
            head[word] = (rest, ln, raw)
        elif word == "new":
            t = rest.split()
            if len(t) != 3 or t[1] != "IN":
                raise RuleSyntaxError(f"expected 'new <sru> IN <state>', but got {s!r}", ln, 1,
                                      raw)
            if t[0] in new_states:
                raise RuleSyntaxError(f"expected each new SRU once, but {t[0]!r} repeats", ln,
                                      1, raw)
            new_states[t[0]] = t[2]
        elif word == "IN":
            t = rest.split()
            if len(t) < 4 or t[1] != "USE" or t[3] != "Q":
                raise RuleSyntaxError(f"expected 'IN <state> USE <option> Q <option>=<q> ...',"
                                      f" but got {s!r}", ln, 1, raw)
            state = t[0]
            if state in policy:
                raise RuleSyntaxError(f"expected each state once, but {state!r} repeats", ln,
                                      1, raw)
            row: dict[str, float] = {}
            for item in t[4:]:
                o, eq, q = item.partition("=")
                if not eq or not o:
                    raise RuleSyntaxError(f"expected <option>=<q>, but got {item!r}", ln,
                                          raw.find(item) + 1, raw)
                row[o] = _num(q, ln, raw, f"Q of {o!r}")
            policy[state] = row
            greedy = max(row, key=lambda o: row[o]) if row else "-"
            if t[2] != "-" and t[2] not in row:
                raise RuleSyntaxError(f"expected USE to name an option with a Q on the line, "
                                      f"but got {t[2]!r}", ln, raw.find(t[2]) + 1, raw)
            if t[2] != "-" and row[t[2]] != row[greedy]:
                raise RuleSyntaxError(f"expected USE to name the option of largest Q "
                                      f"({greedy!r}), but got {t[2]!r}", ln,
                                      raw.find(t[2]) + 1, raw)
        else:
            raise RuleSyntaxError(f"expected composite, states, applicable, segment, q_init, "
                                  f"options, begin skill, new or IN, but got {word!r}", ln, 1,
                                  raw)
    for need in ("composite", "states", "applicable", "segment", "options", "new_skill"):
        if need not in head:
            raise RuleSyntaxError(f"expected a {need!r} line, but there is none", len(lines), 1)
    name = head["composite"][0]
    st, ln, raw = head["states"]
    grid: tuple[tuple[Any, ...], ...] | None = None
    if st != "sru":
        if not st.startswith("grid "):
            raise RuleSyntaxError(f"expected 'states sru' or 'states grid ...', but got {st!r}",
                                  ln, 1, raw)
        entries = []
        for part in st[5:].split(";"):
            t = part.split()
            if len(t) not in (2, 4):
                raise RuleSyntaxError(f"expected '<stimulus> <bins> [<low> <high>]', but got "
                                      f"{part.strip()!r}", ln, raw.find(part.strip()) + 1, raw)
            e: tuple[Any, ...] = (t[0], _int(t[1], ln, raw, "bins"))
            if len(t) == 4:
                e = (*e, _num(t[2], ln, raw, "low"), _num(t[3], ln, raw, "high"))
            entries.append(e)
        grid = tuple(entries)
    ap, ln, raw = head["applicable"]
    firing: float | None
    if ap in ("all", "owner"):
        if (ap == "all") != (grid is not None):
            raise RuleSyntaxError(f"expected 'applicable {'all' if grid else 'owner'}' or a "
                                  f"firing with these states, but got {ap!r}", ln, 1, raw)
        firing = None
    else:
        firing = _num(ap, ln, raw, "the applicable firing")
    seg, ln, raw = head["segment"]
    t = seg.split()
    if len(t) != 2:
        raise RuleSyntaxError(f"expected 'segment <min steps> <max steps>', but got {seg!r}",
                              ln, 1, raw)
    seg_min, seg_max = (_int(v, ln, raw, "segment steps") for v in t)
    q_init = 0.01
    if "q_init" in head:
        q_init = _num(head["q_init"][0], head["q_init"][1], head["q_init"][2], "q_init")
    keep, bind = (_yes_no(head, word) for word in ("keep_option", "bind_new_srus"))
    opts, ln, raw = head["options"]
    options = opts.split()
    new_name, nln, nraw = head["new_skill"]
    expect = options if new_name == "none" else [*options, new_name]
    names = [sk.name for sk in skills]
    if names != expect:
        raise RuleSyntaxError(f"expected skill blocks of {expect} (the options, then the new "
                              f"skill), in order, but got {names}", nln, 1, nraw)
    new_skill = None if new_name == "none" else skills.pop()
    try:
        return CompositeSkill(name, tuple(skills), new_skill, new_states, policy, grid, firing,
                              seg_min, seg_max, q_init, keep, bind)
    except (ValueError, TypeError) as exc:
        raise RuleSyntaxError(f"expected a valid composite skill, but {exc}", 1, 1) from None


def _yes_no(head: dict[str, tuple[str, int, str]], word: str) -> bool:
    """The value of an optional ``<word> yes|no`` header line (no line: False)."""
    if word not in head:
        return False
    value, ln, raw = head[word]
    if value not in ("yes", "no"):
        raise RuleSyntaxError(f"expected '{word} yes' or '{word} no', but got {value!r}", ln,
                              1, raw)
    return value == "yes"


def _as_array(x: Any) -> FloatArray:
    return np.asarray(x, dtype=np.float64)


class CompositePolicy:
    """A composite skill bound to an environment, run greedily step by step.

    Call it with each observation for the action; :attr:`active_skill` names the option
    that gave the last action, :attr:`state` its decision state, :attr:`decisions` the
    option of every decision since :meth:`reset`.
    """

    def __init__(self, composite: CompositeSkill, env: Any,
                 stimulus_names: Sequence[str] | None = None) -> None:
        from .sos import SOSMachine, SOSParams

        self.composite = composite
        params = SOSParams(state_grid=composite.state_grid,
                           applicable_firing=composite.applicable_firing,
                           min_segment_steps=composite.min_segment_steps,
                           max_segment_steps=composite.max_segment_steps)
        self.mach = SOSMachine(SkillGraph.from_skills(*composite.skills), env, stimulus_names,
                             params)
        states = list(self.mach.states)
        index = {s: j for j, s in enumerate(states)}
        opts = composite.options
        self.q = np.full((len(states), len(opts)), composite.q_init)
        for s, row in composite.policy.items():
            for o, q in row.items():
                self.q[index[s], opts.index(o)] = q
        self.new_action: dict[int, FloatArray] = {}
        if composite.new_skill is not None:
            new = composite.new_skill
            if tuple(v.name for v in new.responses) != tuple(v.name for v in self.mach.responses):
                raise ValueError(f"new skill {new.name!r}: expected the responses "
                                 f"{[v.name for v in self.mach.responses]}, but got "
                                 f"{list(new.response_names)}")
            for sru in new.srus:
                a = np.array([g.mean for g in sru.consequent])
                self.new_action[index[composite.new_states[sru.name]]] = np.clip(
                    a, self.mach.act_low, self.mach.act_high)
        self.reset()

    def reset(self, seed: Any = None) -> None:
        """Forget the current option (the next call decides afresh)."""
        self.option: int | None = None
        self.state: int | None = None
        self.k = 0
        self.decisions: list[str] = []

    @property
    def active_skill(self) -> str | None:
        """The option that gave the last action (None before the first call)."""
        return None if self.option is None else self.composite.options[self.option]

    @property
    def state_id(self) -> str | None:
        """The decision state of the active option."""
        return None if self.state is None else self.mach.states[self.state]

    def __call__(self, obs: Any) -> FloatArray:
        m = self.mach
        x, s, best = m.observe(obs)
        seg_max = m.params.max_segment_steps
        seg_min = min(m.params.min_segment_steps, seg_max)
        if self.option is None or (s != self.state and self.k >= seg_min) or self.k >= seg_max:
            allowed = m.options(s, best, s in self.new_action, self.composite.bind_new_srus)
            if not allowed:
                allowed = list(range(m.n_skills))
            v = self.q[s, allowed]
            keep = self.option if (self.composite.keep_option and self.option is not None
                                   and self.option < m.n_skills) else None
            if keep is not None and keep in allowed and self.q[s, keep] >= v.max():
                self.option = keep
            else:
                self.option = int(allowed[int(np.argmax(v))])
            self.state = s
            self.k = 0
            self.decisions.append(self.composite.options[self.option])
        self.k += 1
        if self.option == m.n_skills:  # the new SRU of the decision state
            return self.new_action[self.state].astype(m.dtype)
        return m.skill_action(self.option, x).astype(m.dtype)
