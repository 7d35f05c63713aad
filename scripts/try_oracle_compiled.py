"""Experiment (not used by `gull oracle`): the oracle with its NLPs compiled to C, against CasADi's VM.

Usage: python scripts/try_oracle_compiled.py vm|O0|O1|O2 [nominal|randomized|windy] [EPISODES] [--cache DIR]

Every built NLP is written out with ``solver.generate_dependencies``, compiled with ``gcc -OX
-shared`` once (kept in --cache, default /tmp/gull-oracle-nlp-cache, keyed by the source's hash and
the flag), and loaded with ``casadi.nlpsol("oracle", "ipopt", "NLP.so", options)``. ``vm`` runs
the oracle as it is. Prints each episode's success, touchdown speed and CPU time, the gcc and code
generation time, and the CPU per episode. docs/oracle.md has the figures of 2026-12-24 and why the
step was not adopted.
"""

import argparse
import functools
import hashlib
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gull_env.control.oracle_nlp as onlp  # noqa: E402
import gull_env.control.oracle_solve as osolve  # noqa: E402
from agents.scenarios import oracle_scenario  # noqa: E402
from gull_env.control.oracle import DEFAULT_OPTIONS, solve_episode  # noqa: E402
from gull_env.control.oracle_episode import EpisodeSpec  # noqa: E402
from gull_env.control.oracle_model import casadi  # noqa: E402
from gull_env.control.oracle_run import episode_specs  # noqa: E402

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("flag", choices=["vm", "O0", "O1", "O2"])
p.add_argument("scenario", nargs="?", default="nominal")
p.add_argument("episodes", nargs="?", type=int, default=1)
p.add_argument("--cache", default=os.path.join(tempfile.gettempdir(), "gull-oracle-nlp-cache"))
a = p.parse_args()
ca = casadi()
cache = Path(a.cache)
cache.mkdir(parents=True, exist_ok=True)
built = onlp.nlp_of.__wrapped__
spent = {"gcc_s": 0.0, "codegen_s": 0.0, "compiled": 0, "loaded": 0}


@functools.lru_cache(maxsize=64)
def compiled_nlp(kp, n_frames, objective, exact, settings):
    nlp = built(kp, n_frames, objective, exact, settings)
    if a.flag == "vm":
        return nlp
    t = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        cwd = os.getcwd()
        os.chdir(tmp)  # generate_dependencies writes into the working directory
        try:
            nlp.solver.generate_dependencies("nlp.c", {"with_header": False})
        finally:
            os.chdir(cwd)
        src = Path(tmp) / "nlp.c"
        key = hashlib.sha256(src.read_bytes() + a.flag.encode()).hexdigest()[:20]
        lib = cache / f"{key}.so"
        spent["codegen_s"] += time.perf_counter() - t
        if lib.exists():
            spent["loaded"] += 1
        else:
            t = time.perf_counter()
            part = lib.with_suffix(f".{os.getpid()}.tmp")
            subprocess.run(
                ["gcc", "-fPIC", "-shared", f"-{a.flag}", str(src), "-o", str(part), "-lm"], check=True
            )
            os.replace(part, lib)
            spent["gcc_s"] += time.perf_counter() - t
            spent["compiled"] += 1
    nlp.solver = ca.nlpsol("oracle", "ipopt", str(lib), onlp._solver_options(settings, exact))
    return nlp


osolve.nlp_of = compiled_nlp
if a.scenario == "nominal":
    specs = [EpisodeSpec("GullLanding-v1", {}, None, {"nominal": True})] * a.episodes
else:
    specs = episode_specs(oracle_scenario(a.scenario, "GullLanding-v1", False), a.episodes)
c0 = time.process_time()
for spec in specs:
    r = solve_episode(spec, "min_speed", opts=DEFAULT_OPTIONS)
    speed, cpu_s = r["touchdown_speed_mps"], r["solve_cpu_s"]
    print(f"seed {r['seed']}: success {r['success']}, {speed!r} m/s, {cpu_s:.2f} s CPU")
cpu = time.process_time() - c0
print(f"{a.flag} {a.scenario} x{a.episodes}: {cpu / a.episodes:.2f} s CPU per episode (gcc not counted)")
print(spent)
