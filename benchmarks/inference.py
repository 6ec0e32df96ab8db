"""Inference speed: Skill.act against pyfuzzylite, scikit-fuzzy and simpful.

The rule base of research/peers.md, built identically for every engine: 4 stimuli on
[0, 1] with 5 Gaussian terms each, 2 responses on [0, 1] with 10 Gaussian terms each, 8 and
128 seeded random rules, product AND, 10,000 seeded inputs.

- ``Skill.act``: the batch of 10,000 (µs per sample) and one sample per call (the
  control-loop path, µs per call).  Every figure of every engine is the best of several
  runs, as timeit advises: on a shared 2-core machine the other runs measure the load.
- pyfuzzylite: the skill's own FLL export (:func:`rulebase.formats.fll.dumps`), a Takagi-Sugeno
  weighted average with the same semantics; its outputs are checked against ``act``.
- scikit-fuzzy and simpful: their Mamdani centroid on a 1000-point grid (the nearest they
  offer; a different defuzzifier), one sample per call on a small subset of the inputs.

Where the peers run.  pyfuzzylite pins numpy < 2, and this project runs on numpy 2.  The
script measures ``Skill.act`` in the interpreter that runs it and measures every peer that
it can import there too.  Peers it cannot import are measured in a subprocess of a second
interpreter given by ``--peer-python`` (default: ``$FUZZY_SKILLS_PEER_PYTHON``, else
``/work/venv-interop/bin/python`` if it exists), which runs this same script with
``--peers-only`` and reports JSON; both run in the same invocation, on the same machine, on
the same seeded rule base.  A peer that is importable nowhere is skipped with a line.

BLAS threads: the script sets ``OPENBLAS_NUM_THREADS`` (and OMP/MKL) to 1 for itself and the
peers' subprocess before numpy loads (``FUZZY_SKILLS_BLAS_THREADS=N`` changes it): with two
cores, a threaded OpenBLAS spinning against another busy process makes small products ~3x
slower.  The header line prints the load average, since other work on the machine shows
in every figure.

Run (main venv, peers in the interop venv)::

    /work/venv/bin/python benchmarks/inference.py
    /work/venv/bin/python benchmarks/inference.py --quick        # fewer repeats and samples

The interop venv: ``python3 -m venv /work/venv-interop && /work/venv-interop/bin/pip install
pyfuzzylite scikit-fuzzy simpful "numpy<2" scipy networkx sympy && /work/venv-interop/bin/pip
install -e . --no-deps``.
"""

from __future__ import annotations

import os

# One BLAS thread for every engine (and the peers' subprocess inherits it): on 2 cores a
# threaded OpenBLAS spins against the other process and slows small products ~3x.  Set
# FUZZY_SKILLS_BLAS_THREADS to change it; it must be set before numpy is imported.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, os.environ.get("FUZZY_SKILLS_BLAS_THREADS", "1"))

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rulebase import SRU, Gaussian, Skill, Variable  # noqa: E402
from rulebase.formats.fll import dumps as to_fll  # noqa: E402

N_IN, N_OUT, IN_TERMS, OUT_TERMS = 4, 2, 5, 10
IN_SIGMA = 0.15  # FALCON width of the input terms; fuzzylite/skfuzzy/simpful sd = sigma / sqrt 2


def rule_base(n_rules: int, seed: int = 0) -> tuple[Skill, np.ndarray, np.ndarray]:
    """The skill plus, per rule, the input and output term indices (for the peers)."""
    rng = np.random.default_rng(seed)
    in_centres = np.linspace(0.0, 1.0, IN_TERMS)
    out_centres = np.linspace(0.0, 1.0, OUT_TERMS)
    out_sigma = rng.uniform(0.04, 0.12, size=(N_OUT, OUT_TERMS))
    ins = rng.integers(IN_TERMS, size=(n_rules, N_IN))
    outs = rng.integers(OUT_TERMS, size=(n_rules, N_OUT))
    srus = tuple(
        SRU(
            tuple(Gaussian(float(in_centres[j]), IN_SIGMA) for j in ins[k]),
            tuple(
                Gaussian(float(out_centres[j]), float(out_sigma[o, j]))
                for o, j in enumerate(outs[k])
            ),
            f"r{k}",
        )
        for k in range(n_rules)
    )
    skill = Skill(
        f"bench{n_rules}",
        tuple(Variable(f"x{i}", 0.0, 1.0) for i in range(N_IN)),
        tuple(Variable(f"y{o}", 0.0, 1.0) for o in range(N_OUT)),
        srus,
        and_op="product",
    )
    return skill, ins, outs


def inputs(n: int = 10_000, seed: int = 1) -> np.ndarray:
    return np.random.default_rng(seed).random((n, N_IN))


def _best_time(fn, repeats: int) -> float:
    """Best of ``repeats`` runs (as timeit advises: the others measure the machine's load)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


# ---------------------------------------------------------------------- ours
def time_act(skill: Skill, X: np.ndarray, repeats: int) -> float:
    skill.act(X[:10])
    return _best_time(lambda: skill.act(X), repeats) / len(X) * 1e6


def time_act_one(skill: Skill, X: np.ndarray, calls: int) -> float:
    rows = [np.ascontiguousarray(X[i % len(X)]) for i in range(calls)]
    act = skill.act
    act(rows[0])

    def loop():
        for x in rows:
            act(x)

    return _best_time(loop, 5) / calls * 1e6


# ---------------------------------------------------------------------- peers
def peer_pyfuzzylite(skill, ins, outs, X, repeats):
    import fuzzylite as fl

    engine = fl.FllImporter().from_string(to_fll(skill))

    def run():
        engine.input_values = X
        engine.process()
        return np.asarray(engine.output_values, dtype=float)

    Y = run()
    return _best_time(run, repeats) / len(X) * 1e6, Y.tolist()


def peer_skfuzzy(skill, ins, outs, X, repeats):
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    grid = np.linspace(0.0, 1.0, 1000)
    a = skill.arrays()
    ants = []
    for i in range(N_IN):
        ant = ctrl.Antecedent(grid, f"x{i}")
        for j, m in enumerate(np.linspace(0.0, 1.0, IN_TERMS)):
            ant[f"t{j}"] = fuzz.gaussmf(grid, m, IN_SIGMA / np.sqrt(2.0))
        ants.append(ant)
    cons = []
    for o in range(N_OUT):
        con = ctrl.Consequent(grid, f"y{o}", defuzzify_method="centroid")
        for k, j in enumerate(outs[:, o]):
            name = f"c{j}"
            if name not in con.terms:
                con[name] = fuzz.gaussmf(
                    grid, a.consequent_mean[k, o], a.consequent_sigma[k, o] / np.sqrt(2.0)
                )
        cons.append(con)
    rules = []
    for k in range(len(ins)):
        ante = ants[0][f"t{ins[k, 0]}"]
        for i in range(1, N_IN):
            ante = ante & ants[i][f"t{ins[k, i]}"]
        rules.append(
            ctrl.Rule(
                ante, tuple(cons[o][f"c{outs[k, o]}"] for o in range(N_OUT)), and_func=np.multiply
            )
        )
    t0 = time.perf_counter()
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), cache=False)
    build = time.perf_counter() - t0

    def run():
        Y = np.empty((len(X), N_OUT))
        for n, x in enumerate(X):
            for i in range(N_IN):
                sim.input[f"x{i}"] = float(x[i])
            sim.compute()
            Y[n] = [sim.output[f"y{o}"] for o in range(N_OUT)]
        return Y

    Y = run()
    return _best_time(run, repeats) / len(X) * 1e6, Y.tolist(), build


def peer_simpful(skill, ins, outs, X, repeats):
    import simpful as sf

    fs = sf.FuzzySystem(operators=["AND_PRODUCT"], show_banner=False, verbose=False)
    a = skill.arrays()
    for i in range(N_IN):
        sets = [
            sf.GaussianFuzzySet(mu=float(m), sigma=IN_SIGMA / np.sqrt(2.0), term=f"t{j}")
            for j, m in enumerate(np.linspace(0.0, 1.0, IN_TERMS))
        ]
        fs.add_linguistic_variable(
            f"x{i}", sf.LinguisticVariable(sets, universe_of_discourse=[0.0, 1.0])
        )
    for o in range(N_OUT):
        seen, sets = set(), []
        for k, j in enumerate(outs[:, o]):
            if j not in seen:
                seen.add(j)
                sets.append(
                    sf.GaussianFuzzySet(
                        mu=float(a.consequent_mean[k, o]),
                        sigma=float(a.consequent_sigma[k, o] / np.sqrt(2.0)),
                        term=f"c{j}",
                    )
                )
        fs.add_linguistic_variable(
            f"y{o}", sf.LinguisticVariable(sets, universe_of_discourse=[0.0, 1.0])
        )
    rules = []
    for k in range(len(ins)):
        ante = " AND ".join(f"(x{i} IS t{ins[k, i]})" for i in range(N_IN))
        rules += [f"IF {ante} THEN (y{o} IS c{outs[k, o]})" for o in range(N_OUT)]
    fs.add_rules(rules)

    def run():
        Y = np.empty((len(X), N_OUT))
        for n, x in enumerate(X):
            for i in range(N_IN):
                fs.set_variable(f"x{i}", float(x[i]), verbose=False)
            out = fs.Mamdani_inference([f"y{o}" for o in range(N_OUT)], subdivisions=1000)
            Y[n] = [out[f"y{o}"] for o in range(N_OUT)]
        return Y

    Y = run()
    return _best_time(run, repeats) / len(X) * 1e6, Y.tolist()


PEERS = ("pyfuzzylite", "scikit-fuzzy", "simpful")
MODULES = {"pyfuzzylite": "fuzzylite", "scikit-fuzzy": "skfuzzy", "simpful": "simpful"}


def importable(peer: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(MODULES[peer]) is not None


def measure_peers(peers, sizes, n_small, repeats) -> dict:
    """{peer: {n_rules: {...}}} for the peers importable here."""
    X = inputs()
    result: dict = {"numpy": np.__version__}
    for peer in peers:
        result[peer] = {}
        for n_rules in sizes:
            skill, ins, outs = rule_base(n_rules)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                if peer == "pyfuzzylite":
                    us, Y = peer_pyfuzzylite(skill, ins, outs, X, repeats)
                    entry = {"us": us, "n": len(X), "Y_head": Y[:n_small]}
                    entry["max_abs_diff"] = None
                    result[peer][str(n_rules)] = entry | {"Y_all": Y}
                elif peer == "scikit-fuzzy":
                    us, Y, build = peer_skfuzzy(skill, ins, outs, X[:n_small], 1)
                    result[peer][str(n_rules)] = {
                        "us": us,
                        "n": n_small,
                        "Y_head": Y,
                        "build_s": build,
                    }
                else:
                    us, Y = peer_simpful(skill, ins, outs, X[:n_small], 1)
                    result[peer][str(n_rules)] = {"us": us, "n": n_small, "Y_head": Y}
    return result


def default_peer_python() -> str | None:
    env = os.environ.get("FUZZY_SKILLS_PEER_PYTHON")
    if env:
        return env
    path = Path("/work/venv-interop/bin/python")
    return str(path) if path.exists() else None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and peer samples")
    parser.add_argument(
        "--peer-python",
        default=default_peer_python(),
        help="interpreter for the peers not importable here (numpy < 2)",
    )
    parser.add_argument("--peers-only", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument(
        "--samples",
        type=int,
        default=None,
        help="inputs per scikit-fuzzy/simpful measurement (default 20)",
    )
    args = parser.parse_args(argv)
    repeats = 3 if args.quick else 7
    n_small = args.samples or (5 if args.quick else 20)
    sizes = (8, 128)

    if args.peers_only:
        peers = [p for p in PEERS if importable(p)]
        json.dump(measure_peers(peers, sizes, n_small, repeats), sys.stdout)
        return 0

    X = inputs()
    print(
        f"# fuzzy-skills inference benchmark: numpy {np.__version__}, Python "
        f"{sys.version.split()[0]}, {os.cpu_count()} cores, BLAS threads "
        f"{os.environ['OPENBLAS_NUM_THREADS']}, load average {os.getloadavg()[0]:.2f}; {len(X)} "
        f"inputs, 4 stimuli x 5 terms, 2 responses x 10 terms, product AND"
    )
    ours: dict[int, dict[str, float]] = {}
    for n_rules in sizes:
        skill, _, _ = rule_base(n_rules)
        ours[n_rules] = {
            "batch": time_act(skill, X, repeats * 3),
            "one": time_act_one(skill, X, 2000 if args.quick else 20000),
        }

    here = [p for p in PEERS if importable(p)]
    peers = measure_peers(here, sizes, n_small, repeats) if here else {}
    elsewhere = [p for p in PEERS if p not in here]
    if elsewhere and args.peer_python:
        cmd = [
            args.peer_python,
            str(Path(__file__).resolve()),
            "--peers-only",
            "--samples",
            str(n_small),
        ]
        if args.quick:
            cmd.append("--quick")
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            print(
                f"# peers in {args.peer_python}: failed ({proc.stderr.strip().splitlines()[-1:]})"
            )
        else:
            remote = json.loads(proc.stdout)
            for p in elsewhere:
                if p in remote:
                    peers[p] = remote[p]
                    peers[p]["where"] = f"{args.peer_python} (numpy {remote['numpy']})"
    for p in PEERS:
        if p not in peers:
            print(
                f"# {p}: skipped (not importable here"
                f"{' nor in ' + args.peer_python if args.peer_python else '; no --peer-python'})"
            )

    print()
    print(f"{'engine':<44} {'8 rules':>12} {'128 rules':>12}   (µs per sample)")
    print(
        f"{'Skill.act, batch of 10,000':<44} {ours[8]['batch']:>12.3f} {ours[128]['batch']:>12.3f}"
    )
    print(
        f"{'Skill.act, one sample per call':<44} {ours[8]['one']:>12.2f} {ours[128]['one']:>12.2f}"
    )
    labels = {
        "pyfuzzylite": "pyfuzzylite TSK weighted average (FLL export)",
        "scikit-fuzzy": "scikit-fuzzy Mamdani centroid, per sample",
        "simpful": "simpful Mamdani centroid, per sample",
    }
    for p in PEERS:
        if p in peers:
            r = peers[p]
            print(
                f"{labels[p]:<44} {r['8']['us']:>12.2f} {r['128']['us']:>12.2f}"
                f"   n={r['8']['n']}{'  in ' + r['where'] if 'where' in r else ''}"
            )
    print()
    print("ratio peer / Skill.act batch (same run):")
    for p in PEERS:
        if p in peers:
            r = peers[p]
            print(
                f"  {p:<14} 8 rules: {r['8']['us'] / ours[8]['batch']:>10.1f}x   "
                f"128 rules: {r['128']['us'] / ours[128]['batch']:>10.1f}x"
            )
    if "pyfuzzylite" in peers:
        for n_rules in sizes:
            skill, _, _ = rule_base(n_rules)
            diff = np.abs(
                np.asarray(peers["pyfuzzylite"][str(n_rules)]["Y_all"]) - skill.act(X)
            ).max()
            print(
                f"  pyfuzzylite agrees with Skill.act on {len(X)} inputs, {n_rules} rules: "
                f"max |diff| = {diff:.2e}"
            )
    for p in ("scikit-fuzzy", "simpful"):
        if p in peers:
            for n_rules in sizes:
                skill, _, _ = rule_base(n_rules)
                Yp = np.asarray(peers[p][str(n_rules)]["Y_head"])
                diff = np.abs(Yp - skill.act(X[: len(Yp)])).max()
                print(
                    f"  {p} (Mamdani centroid, another defuzzifier) vs Skill.act, {n_rules} rules: "
                    f"max |diff| = {diff:.3f}"
                )
    print()
    print("targets (issue 2):")
    checks = [
        ("128 rules batch <= 1.5 µs/sample", ours[128]["batch"] <= 1.5),
        ("8 rules batch <= 0.3 µs/sample", ours[8]["batch"] <= 0.3),
        ("single-sample act, 8 SRUs <= 10 µs", ours[8]["one"] <= 10.0),
    ]
    if "pyfuzzylite" in peers:
        checks.append(
            (
                "128 rules >= 3x faster than pyfuzzylite",
                peers["pyfuzzylite"]["128"]["us"] >= 3 * ours[128]["batch"],
            )
        )
    for p in ("scikit-fuzzy", "simpful"):
        if p in peers:
            checks.append(
                (
                    f">= 1000x faster than {p} (8 and 128 rules)",
                    all(peers[p][str(n)]["us"] >= 1000 * ours[n]["batch"] for n in sizes),
                )
            )
    for text, ok in checks:
        print(f"  [{'met' if ok else 'MISSED'}] {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
