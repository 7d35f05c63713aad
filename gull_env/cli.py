"""The `gull` command line. Sub-commands only parse arguments and call modules."""

from __future__ import annotations

import argparse
import math
import signal
import sys
import threading
from pathlib import Path

from .core.checks import check_positive_int
from .core.constants import SIM_DT_S

__all__ = ["main"]


def _cmd_reproduce(args) -> int:
    from .core.species import species_from_args
    from .paper.reproduce import format_summary, reproduce

    summary = reproduce(
        args.out,
        args.flight,
        v0=None if args.v0 is None else tuple(args.v0),
        dt=args.dt,
        force=args.force,
        progress=not args.no_progress,
        species=species_from_args(args),
    )
    print(format_summary(summary))
    print(f"wrote {args.out}/summary.json, sweep.csv and figures")
    return 0


def _needs_agents(what: str) -> None:
    """MissingExtraError naming the [agents] extra where torch or stable-baselines3 is missing."""
    from .core.checks import import_extra

    import_extra("stable_baselines3", "agents", what)


def _cmd_train(args) -> int:
    import json

    _needs_agents("gull train")
    from agents.train.training import train, train_seeds

    seeds = _seed_list(args.seeds) if args.seeds is not None else None
    run = train if seeds is None else (lambda algo, **kw: train_seeds(algo, seeds, **kw))
    paths = run(
        args.algo,
        **({"seed": args.seed} if seeds is None else {}),
        env_id=args.env_id,
        timesteps=args.timesteps,
        out=args.out,
        tensorboard=args.tensorboard,
        progress=not args.no_progress,
        force=args.force,
        conf_file=args.conf_file,
        eval_every=args.eval_every,
        eval_episodes=args.eval_episodes,
        eval_scenario=args.eval_scenario,
        num_threads=args.num_threads,
        allow_code=args.allow_code,
        demos=args.demos,
        pin_demos=not args.unpin_demos,
        wind_demos=args.wind_demos,
    )
    for path in [paths] if seeds is None else paths:
        meta = path.with_suffix(".json")
        wall = json.loads(meta.read_text())["wall_time_s"]
        print(f"saved {path} and {meta} (training wall time {wall:.1f} s)")
    return 0


def _seed_list(text: str) -> list[int]:
    """``--seeds 0,1,2`` as integers; ValueError naming --seeds."""
    try:
        seeds = [int(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise ValueError(f"--seeds {text!r}: expected comma-separated integers, e.g. 0,1,2,3,4") from None
    if not seeds:
        raise ValueError(f"--seeds {text!r}: no seed given")
    return seeds


def _mpc_settings(args) -> dict:
    """The MPC variants' settings of ``gull evaluate``'s --mpc-* options, --workers and --scheduler."""
    from .control.mpc import MPCOptions

    if args.workers is not None:
        check_positive_int("--workers", args.workers)
    for flag, value in (
        ("--mpc-replan-every", args.mpc_replan_every),
        ("--mpc-horizon-frames", args.mpc_horizon),
    ):
        if value is not None:
            check_positive_int(flag, value)
    if not (math.isfinite(args.mpc_wind_filter_s) and 0 < args.mpc_wind_filter_s <= 10):
        raise ValueError(f"--mpc-wind-filter-s must be in (0, 10] s, got {args.mpc_wind_filter_s!r}")
    opts = MPCOptions(
        replan_every=args.mpc_replan_every,
        horizon_frames=args.mpc_horizon,
        wind_model=args.mpc_wind,
        wind_filter_s=args.mpc_wind_filter_s,
    )
    return {"opts": opts, "workers": args.workers, "scheduler": args.scheduler}


def _cmd_evaluate(args) -> int:
    _needs_agents("gull evaluate")
    from agents.evaluate.evaluation import evaluate

    def names(text):
        return None if text is None else [p.strip() for p in text.split(",") if p.strip()]

    res = evaluate(
        args.out,
        names(args.policies),
        names(args.scenarios),
        args.episodes,
        env_id=args.env_id,
        scenario_files=args.scenario_file,
        model_dir=args.model_dir,
        oracle_dir=args.oracle,
        force=args.force,
        progress=not args.no_progress,
        allow_code=args.allow_code,
        mpc=_mpc_settings(args),
    )
    print((Path(args.out) / "evaluation.md").read_text())
    for text in res["warnings"]:
        print(f"gull evaluate: warning: {text}", file=sys.stderr)
    print(
        f"wrote {args.out}/evaluation.json, evaluation.md, episodes/ and figures ({res['wall_time_s']:.1f} s)"
    )
    return 0


def _add_reproduce(sub) -> None:
    from .core.species import add_species_arguments

    p = sub.add_parser(
        "reproduce", help="reproduce the paper's Sec. 3.2 (sweep, patterns, fit) and its figures"
    )
    p.add_argument("--out", default="results/reproduce", help="output directory (default: %(default)s)")
    p.add_argument(
        "--flight",
        default=None,
        help="flight CSV with columns t, x, z, alpha (theta drawn if present), any frame rate and length: "
        "the last 1.5 s are analysed (default: the bundled reference reconstruction)",
    )
    add_species_arguments(p)
    p.add_argument(
        "--v0",
        type=float,
        nargs=2,
        metavar=("VX", "VZ"),
        default=None,
        help="initial velocity [m/s] (default: Table 1 for the reference flight, else from the flight)",
    )
    p.add_argument("--dt", type=float, default=SIM_DT_S, help="RK4 step [s] (default: %(default)s)")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=_cmd_reproduce)


def _add_train(sub, scenarios) -> None:
    p = sub.add_parser("train", help="train an SB3 agent (PPO or SAC) on GullLanding-v0 or -v1")
    p.add_argument("--algo", required=True, choices=["ppo", "sac"], help="the SB3 algorithm")
    p.add_argument(
        "--env-id",
        default="GullLanding-v0",
        help="the env, whose entry of the hyperparameter file is used (default: %(default)s)",
    )
    p.add_argument(
        "--seed", type=int, default=0, help="seed of the model and the envs (default: %(default)s)"
    )
    p.add_argument(
        "--seeds",
        default=None,
        metavar="K,K,...",
        help="train once per seed, from scratch: OUT_seedK.zip (+ .json) for each (instead of --seed)",
    )
    p.add_argument(
        "--timesteps",
        type=int,
        default=None,
        help="environment steps to train (default: n_timesteps of the hyperparameter file); "
        "0 with PPO and demos: the behaviour cloning alone",
    )
    p.add_argument(
        "--out",
        default=None,
        help="model path (.zip; a .json of the exact configuration goes "
        "beside it); default runs/ALGO_ENVID.zip",
    )
    p.add_argument("--tensorboard", default=None, metavar="DIR", help="log to TensorBoard in DIR")
    p.add_argument(
        "--conf-file",
        default=None,
        metavar="YML",
        help="hyperparameters in rl-zoo3's format (default: agents/hyperparams/ALGO.yml)",
    )
    p.add_argument(
        "--eval-every",
        type=int,
        default=None,
        metavar="N",
        help="every N timesteps, evaluate the current model and append to OUT.curve.csv (learning curve)",
    )
    p.add_argument(
        "--eval-episodes", type=int, default=100, help="episodes per --eval-every row (default: %(default)s)"
    )
    p.add_argument(
        "--eval-scenario",
        default="randomized",
        help="built-in scenario of the env id for the learning curve (default: %(default)s)",
    )
    p.add_argument(
        "--num-threads",
        type=int,
        default=None,
        metavar="N",
        help="PyTorch threads (default: 1, faster for these small networks, unless OMP_NUM_THREADS "
        "or MKL_NUM_THREADS is set)",
    )
    _add_demo_args(p)
    _add_allow_code(p, "--conf-file")
    p.add_argument("--force", action="store_true", help="replace an existing model file")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=_cmd_train)


def _add_demo_args(p) -> None:
    """`gull train`'s demonstration arguments (agents/train/demo_training.py)."""
    p.add_argument(
        "--demos",
        default=None,
        metavar="ORACLE_JSON",
        help="the successful programs of this oracle.json, replayed in the training env in still air "
        "(agents/train/demos.py): SAC pins them in its replay buffer; PPO clones them (actor and critic) "
        "before training",
    )
    p.add_argument(
        "--wind-demos",
        default=None,
        metavar="ORACLE_JSON",
        help="as --demos, but replayed in the training env with its wind: the oracle's scenario must be "
        "the training distribution (its seeds other than the evaluation scenarios')",
    )
    p.add_argument(
        "--unpin-demos",
        action="store_true",
        help="with --demos, SAC only: let the online transitions overwrite them once the buffer is full",
    )


def _add_evaluate(sub, scenarios) -> None:  # noqa: ARG001  (the built-in names come per env id)
    from .envs.scenarios import builtin_names  # file names only: nothing is parsed

    builtin = "; ".join(f"{env}: {', '.join(found)}" for env, found in builtin_names().items())
    p = sub.add_parser(
        "evaluate",
        help="landing accuracy of policies in scenarios (built-in, or YAML files of your own)",
    )
    p.add_argument(
        "--env-id",
        default=None,
        help="GullLanding-v0 or GullLanding-v1 (default: the scenario files' env id, else GullLanding-v0)",
    )
    p.add_argument(
        "--policies",
        default=None,
        help="comma-separated policy names (default: seagull,ppo,sac,glide,flare on GullLanding-v0; "
        "elsewhere the hand-written ones and the agents with a committed model for the env id)",
    )
    p.add_argument(
        "--scenarios",
        default=None,
        help=f"comma-separated built-in scenarios of the env id ({builtin}); default: all of them, "
        "or none when --scenario-file is given",
    )
    p.add_argument(
        "--scenario-file",
        action="append",
        default=[],
        metavar="FILE.yml",
        help="a scenario of your own (env_id, seed, episodes, env_kwargs, reset_options; "
        "docs/how-to/scenario-file.md), named by its file's stem; repeatable",
    )
    p.add_argument(
        "--episodes",
        type=int,
        default=None,
        help="episodes per scenario, at most 1000, all in one batched env per policy (default: each "
        "scenario's own; the built-in ones have 100)",
    )
    p.add_argument(
        "--out",
        default="results/evaluate",
        help="output directory: evaluation.json/.md, figures, episodes/POLICY.SCENARIO.json "
        "(default: %(default)s)",
    )
    p.add_argument(
        "--model-dir",
        default=None,
        help="directory with ppo_/sac_ENV_ID.zip and/or ppo_/sac_ENV_ID_seedK.zip (two or more seeds: "
        "each seed and their IQM are reported) (default: the committed agents/models)",
    )
    p.add_argument(
        "--oracle",
        default=None,
        metavar="DIR",
        help="a directory of gull oracle outputs (DIR/**/oracle.json, one per scenario, matched by "
        "their scenario and env_id): an oracle row and per-episode regret (docs/how-to/train-evaluate.md)",
    )
    _add_allow_code(p, "a model's .json")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    m = p.add_argument_group(
        "MPC",
        "the causal model-predictive controller, policies mpc (true model), mpc-coef+10, mpc-coef-10, "
        "mpc-mass+5, mpc-mass-5, mpc-still-air (model errors); GullLanding-v1 only, one process per "
        "episode (docs/explanation/mpc.md)",
    )
    m.add_argument(
        "--mpc-replan-every",
        type=int,
        default=3,
        metavar="K",
        help="re-plan every K frames (default: %(default)s)",
    )
    m.add_argument(
        "--mpc-horizon-frames",
        dest="mpc_horizon",
        type=int,
        default=None,
        metavar="H",
        help="the perch must lie within H frames of now (default: the episode's time limit)",
    )
    m.add_argument(
        "--mpc-wind",
        choices=("hold", "filter"),
        default="hold",
        help="the wind forecast: the last estimate from the sensed airflow held, or an exponential "
        "filter of the estimates (default: %(default)s; mpc-still-air ignores the airflow)",
    )
    m.add_argument(
        "--mpc-wind-filter-s",
        type=float,
        default=0.1,
        metavar="S",
        help="time constant of --mpc-wind filter [s] (default: %(default)s)",
    )
    m.add_argument(
        "--workers",
        type=int,
        default=None,
        help="processes for the MPC's episodes, >= 1 (default: every core)",
    )
    m.add_argument(
        "--scheduler",
        default=None,
        metavar="SPEC",
        help="run the MPC's episodes on Dask: local:N, tcp://host:8786 or tls://host:8786 (the [cluster] "
        "extra; whoever reaches a scheduler can run code here: docs/explanation/security.md)",
    )
    p.set_defaults(func=_cmd_evaluate)


def _add_allow_code(p, what: str) -> None:
    p.add_argument(
        "--allow-code",
        action="store_true",
        help=f"let {what} name env_wrapper classes outside agents.wrappers and gymnasium.wrappers: "
        "this imports and runs code the file names; only for files you trust (docs/explanation/security.md)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The `gull` parser: reproduce (paper), train and evaluate (agents), track (field pipeline)."""
    from .control.oracle_cli import add_oracle_parser
    from .envs.scenarios import SCENARIOS  # names only: importing it loads no SB3 or torch
    from .field.cli import add_track_parser
    from .field.forces_cli import add_forces_parser
    from .fit.cli import add_fit_parser
    from .scale.cli import add_sweep_parser

    parser = argparse.ArgumentParser(
        prog="gull", description="gull-landing: the seagull landing study as software"
    )
    parser.add_argument(
        "--debug", action="store_true", help="show the full traceback of an error instead of one line"
    )
    sub = parser.add_subparsers(dest="command", required=True)
    _add_reproduce(sub)
    _add_train(sub, list(SCENARIOS))
    _add_evaluate(sub, list(SCENARIOS))
    add_track_parser(sub)
    add_fit_parser(sub)
    add_sweep_parser(sub)
    add_oracle_parser(sub)
    add_forces_parser(sub)
    return parser


def _one_line(exc: BaseException) -> str:
    """The message of an expected failure on one line (an OSError names its file)."""
    if isinstance(exc, OSError) and exc.strerror and exc.filename is not None:
        text = f"{exc.filename}: {exc.strerror}"
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


def _on_sigterm(signum, frame):  # noqa: ARG001
    """SIGTERM as SystemExit, so that staged outputs are cleaned up and locks released.

    Noted first (gull_env.core.outputs.note_termination): where the exception is lost, no staged
    output is renamed into place and the command still exits with 128 + signum.
    """
    from .core.outputs import note_termination

    note_termination(signum)
    raise SystemExit(128 + signum)


def main(argv=None) -> int:
    """Run the `gull` command ``argv``; an expected failure prints one line and returns 2.

    Expected failures are bad input (ValueError), files that cannot be read or written or
    an output that exists or is locked (OSError), and a missing optional dependency. With
    ``--debug`` they raise, with their traceback; anything else (a bug) always does.
    """
    from .core.checks import MissingExtraError
    from .core.outputs import note_termination, termination_requested

    parser = build_parser()
    args = parser.parse_args(argv)
    previous = None
    note_termination(None)
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        code = args.func(args)
        signum = termination_requested()  # a SIGTERM whose SystemExit was lost on the way
        return code if signum is None else 128 + signum
    except (ValueError, OSError, MissingExtraError) as exc:
        if args.debug:
            raise
        print(f"gull {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if args.debug:
            raise
        print(f"gull {args.command}: interrupted; no partial output was kept", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
