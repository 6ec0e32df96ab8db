"""A mutation campaign over the file readers: every mutated file loads or raises a library error.

Valid files of each readable format (``.rules``, ``.json`` and ``.fll`` of the shipped
example skills; a ``.csv`` and ``.npz`` of demonstrations, the NPZ both stored and
compressed) are mutated -- bytes flipped, the file truncated, bytes inserted (a dictionary
of awkward ones: a BOM, NUL, brackets, quotes, ``NaN``, ``1e999``, 400-digit integers,
Arabic-Indic and fullwidth digits, invalid UTF-8), slices duplicated or deleted, nesting
100,000 deep, numbers replaced by huge ones, a BOM put in front; in NPZ archives also the
``.npy`` members, rewritten into a valid archive -- and read with :func:`rulebase.load_skill`
or :func:`rulebase.demos.load_demonstrations`.  A reader may load a file or raise one of the
library's errors (:class:`~rulebase.errors.RuleSyntaxError`,
:class:`~rulebase.errors.FormatError`, :class:`~rulebase.errors.UnknownVariableError`);
any other exception is counted as an escape.

Printed: per format, the files tried, how many loaded, how many raised a library error,
and the escapes (with the first example of each exception type).  The exit status is 1
if anything escaped.  ``tests/rulebase/test_mutation.py`` runs the same mutations under
hypothesis at a small budget.

Run::

    /work/venv/bin/python benchmarks/mutation.py --n 10000 --seed 0
"""

from __future__ import annotations

import argparse
import io
import random
import re
import sys
import tempfile
import time
import warnings
import zipfile
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rulebase.demos import load_demonstrations
from rulebase.errors import FormatError, RuleSyntaxError, UnknownVariableError
from rulebase.io import SUFFIXES, example_names, example_path, load_skill

LIBRARY_ERRORS = (RuleSyntaxError, FormatError, UnknownVariableError)
FORMATS = (".rules", ".json", ".fll", ".csv", ".npz")

AWKWARD = (
    b"\xef\xbb\xbf",
    b"\x00",
    b"[",
    b"]",
    b"{",
    b"}",
    b'"',
    b",",
    b"\n",
    b"\r\n",
    b"#",
    b"NaN",
    b"Infinity",
    b"-inf",
    b"1e999",
    b"-1e-400",
    b"9" * 400,
    b"1_000",
    b"1+2j",
    "\u0663".encode(),
    "\uff11.\uff15".encode(),
    b"\xff\xfe",
    b"\xc3",
    b"\xed\xa0\x80",
    b"G(",
    b" AND ",
    b"rule r9: IF ",
    b'"format": ',
    b"term: t9 Gaussian 0 1",
)
_DIGITS = re.compile(rb"[0-9][0-9.eE+-]*")


# ---------------------------------------------------------------------- valid files
def seed_files() -> dict[str, list[bytes]]:
    """Valid files of each readable format, as bytes."""
    skills = [load_skill(example_path(n)) for n in example_names()]
    out: dict[str, list[bytes]] = {}
    for suffix in (".rules", ".json", ".fll"):
        dumps = SUFFIXES[suffix][0]
        out[suffix] = [dumps(s).encode("utf-8") for s in skills]
    rng = np.random.default_rng(0)
    cols = {"a": rng.uniform(0, 4, 6), "b": rng.uniform(-1, 1, 6), "y": rng.uniform(-1, 1, 6)}
    rows = ["a,b,y"] + [",".join(repr(float(cols[c][i])) for c in cols) for i in range(6)]
    out[".csv"] = [("\n".join(rows) + "\n").encode("ascii")]
    npz = []
    for save in (np.savez, np.savez_compressed):
        buf = io.BytesIO()
        save(buf, **cols)
        npz.append(buf.getvalue())
    out[".npz"] = npz
    return out


# ---------------------------------------------------------------------- mutations
def _flip(data: bytes, rng: random.Random) -> bytes:
    if not data:
        return data
    b = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        i = rng.randrange(len(b))
        b[i] = b[i] ^ (1 << rng.randrange(8)) if rng.random() < 0.7 else rng.randrange(256)
    return bytes(b)


def _truncate(data: bytes, rng: random.Random) -> bytes:
    return data[: rng.randrange(len(data) + 1)]


def _insert(data: bytes, rng: random.Random) -> bytes:
    i = rng.randrange(len(data) + 1)
    piece = rng.choice(AWKWARD) if rng.random() < 0.8 else rng.randbytes(rng.randint(1, 8))
    return data[:i] + piece * rng.choice((1, 1, 2, 50)) + data[i:]


def _duplicate(data: bytes, rng: random.Random) -> bytes:
    if not data:
        return data
    i = rng.randrange(len(data))
    j = min(len(data), i + rng.randint(1, 200))
    k = rng.randrange(len(data) + 1)
    return data[:k] + data[i:j] * rng.randint(1, 3) + data[k:]


def _delete(data: bytes, rng: random.Random) -> bytes:
    if not data:
        return data
    i = rng.randrange(len(data))
    return data[:i] + data[i + rng.randint(1, 50) :]


def _nest(data: bytes, rng: random.Random) -> bytes:
    i = rng.randrange(len(data) + 1)
    opener = rng.choice((b"[", b"{", b'{"a": ', b"(", b"G("))
    return data[:i] + opener * rng.choice((40, 1000, 100_000)) + data[i:]


def _huge_number(data: bytes, rng: random.Random) -> bytes:
    spans = [m.span() for m in _DIGITS.finditer(data)]
    if not spans:
        return _insert(data, rng)
    i, j = rng.choice(spans)
    huge = rng.choice((b"9" * rng.choice((20, 309, 400, 5000)), b"1e999", b"1e-999", b"-0"))
    return data[:i] + huge + data[j:]


def _bom(data: bytes, rng: random.Random) -> bytes:
    return b"\xef\xbb\xbf" + data


MUTATIONS: dict[str, Callable[[bytes, random.Random], bytes]] = {
    "flip": _flip,
    "truncate": _truncate,
    "insert": _insert,
    "duplicate": _duplicate,
    "delete": _delete,
    "nest": _nest,
    "huge number": _huge_number,
    "bom": _bom,
}


def _mutate_members(data: bytes, rng: random.Random) -> bytes:
    """Mutate the ``.npy`` members of an archive and write them into a valid archive."""
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        members = [(i.filename, zf.read(i)) for i in zf.infolist()]
    buf = io.BytesIO()
    method = rng.choice((zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED))
    with warnings.catch_warnings(), zipfile.ZipFile(buf, "w", compression=method) as zf:
        warnings.simplefilter("ignore")  # a duplicated member name is one of the mutations
        for name, content in members:
            if rng.random() < 0.6:
                content = mutate(content, rng, members=False)
            if rng.random() < 0.05:
                name = rng.choice(("a.txt", "b.npy", name + "x", ""))
            zf.writestr(name or "x.npy", content)
    return buf.getvalue()


def mutate(data: bytes, rng: random.Random, *, members: bool = False) -> bytes:
    """One to three mutations of ``data`` (with ``members``, maybe inside an archive)."""
    if members and rng.random() < 0.5:
        data = _mutate_members(data, rng)
        if rng.random() < 0.7:
            return data
    for _ in range(rng.choice((1, 1, 1, 2, 3))):
        data = MUTATIONS[rng.choice(list(MUTATIONS))](data, rng)
    return data


# ---------------------------------------------------------------------- reading
def read(path: Path) -> None:
    """Read ``path`` with the library's reader for its suffix."""
    if path.suffix in (".csv", ".npz"):
        load_demonstrations(path, ["a", "b"], ["y"])
    else:
        load_skill(path)


def try_file(path: Path, data: bytes) -> BaseException | None:
    """Write ``data`` to ``path`` and read it: None, a library error, or what escaped."""
    path.write_bytes(data)
    try:
        read(path)
    except Exception as exc:  # a library error, or an escape: what the campaign counts
        return exc
    return None


def campaign(
    n: int, seed: int, folder: Path
) -> tuple[dict[str, Counter[str]], dict[str, str]]:
    """Try ``n`` mutated files per format.

    Returns
    -------
    counts : dict of suffix to Counter
        ``tried``, ``loaded``, ``library error``, ``escaped`` and ``escaped TYPE``.
    examples : dict of str to str
        ``"suffix TYPE"`` -> the message of the first escape of that type.
    """
    rng = random.Random(seed)
    seeds = seed_files()
    results: dict[str, Counter[str]] = {}
    examples: dict[str, str] = {}
    for suffix in FORMATS:
        counts: Counter[str] = Counter()
        path = folder / f"m{suffix}"
        for _ in range(n):
            data = mutate(rng.choice(seeds[suffix]), rng, members=suffix == ".npz")
            exc = try_file(path, data)
            counts["tried"] += 1
            if exc is None:
                counts["loaded"] += 1
            elif isinstance(exc, LIBRARY_ERRORS):
                counts["library error"] += 1
            else:
                counts["escaped"] += 1
                counts[f"escaped {type(exc).__name__}"] += 1
                examples.setdefault(f"{suffix} {type(exc).__name__}", str(exc)[:160])
        results[suffix] = counts
    return results, examples


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000, help="mutated files per format")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    if args.n < 1:
        ap.error(f"--n: expected an integer >= 1, but got {args.n}")
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        results, examples = campaign(args.n, args.seed, Path(tmp))
    print(f"mutation campaign: --n {args.n} --seed {args.seed}, "
          f"{time.perf_counter() - t0:.0f} s")
    print(f"{'format':8} {'tried':>7} {'loaded':>7} {'library error':>14} {'escaped':>8}")
    escaped = 0
    for suffix, c in results.items():
        print(f"{suffix:8} {c['tried']:7} {c['loaded']:7} {c['library error']:14} "
              f"{c['escaped']:8}")
        escaped += c["escaped"]
        for key, v in sorted(c.items()):
            if key.startswith("escaped "):
                kind = key[len("escaped ") :]
                print(f"    {kind}: {v}, e.g. {examples[f'{suffix} {kind}']!r}")
    print(f"exceptions outside the library's errors: {escaped}")
    return 1 if escaped else 0


if __name__ == "__main__":
    raise SystemExit(main())
