"""The `pps-drake` command line.

Results go to stdout (a table, or JSON with `--json`); progress, "wrote ..." lines and diagnostics go to
stderr (`-q` keeps only warnings, `-v` adds Drake's own). Errors are one line on stderr and a non-zero
exit (2 for bad input), never a traceback (set PPS_DRAKE_DEBUG=1 to see one).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from pathlib import Path

from pps_drake import __version__
from pps_drake.logs import Progress, log, setup_logging
from pps_drake.runlock import RunLock


def _print_result(args, table: str, data) -> None:
    """The command's result on stdout: the table, or with --json the data."""
    print(json.dumps(data, indent=2, default=str) if args.json else table)


def _wrote(*paths) -> None:
    log.info("wrote " + ", ".join(str(p) for p in paths))


def _meshcat(args):
    """A live Meshcat if --meshcat was given (its URL on stderr), else None."""
    if not getattr(args, "meshcat", False):
        return None
    from pydrake.geometry import Meshcat
    meshcat = Meshcat()
    print(f"Meshcat is live at {meshcat.web_url()}", file=sys.stderr, flush=True)
    return meshcat


def _hold_meshcat(meshcat) -> None:
    """Keep a live viewer open until the user is done with it (only when someone can answer)."""
    if meshcat is not None and sys.stdin.isatty():
        input("the run is over; press Enter to close Meshcat ")


def _scene(args) -> int:
    from pps_drake.config import load_world_config
    from pps_drake.scene import write_scene
    with RunLock(args.out):
        scene = write_scene(args.out, load_world_config(args.config), seed=args.seed)
    _wrote(*(Path(args.out) / n for n in ("rgb.png", "depth.png", "label.png", "scene.json", "config.yaml")))
    facts = {k: scene[k] for k in ("home_q", "palm_uv_depth")}
    _print_result(args, json.dumps(facts), scene)
    return 0


def _graph_paths(out: Path) -> dict:
    return {"summary": out.with_name(out.stem + ".summary.json"), "config": out.with_name(out.stem + ".config.yaml"),
            "fig3a": out.with_name(out.stem + ".fig3a.png"), "fig3b": out.with_name(out.stem + ".fig3b.png")}


def side_by_side(summary: dict) -> str:
    """Our Experiment 1 counts beside the paper's."""
    from pps_drake.report.paper import EXPERIMENT_1
    rows = ["nodes", "chain_edges", "chain_edges_shorter_than_mean", "heuristic_edges_added", "total_edges",
            "complete_graph_fraction", "mean_chain_edge_length"]
    lines = [f"{'Experiment 1':34s} {'ours':>12s} {'paper':>12s}"]
    for key in rows:
        ours, theirs = summary.get(key), EXPERIMENT_1.get(key)
        fmt = (lambda x: "n/a" if x is None else f"{x:.4f}" if isinstance(x, float) else f"{x:,}")
        lines.append(f"{key:34s} {fmt(ours):>12s} {fmt(theirs):>12s}")
    lines.append(f"{'rejections':34s} {json.dumps(summary.get('rejections', {}))}")
    return "\n".join(lines)


def _babble(args) -> int:
    with RunLock(args.out, folder=False):
        return _babble_locked(args)


def _babble_locked(args) -> int:
    from pps_drake.config import dump_config, load_run_config
    from pps_drake.experiments.babble import babble
    from pps_drake.fileio import write_atomic, write_json
    from pps_drake.report.figures import figure_3a, figure_3b
    from pps_drake.sim.ground_truth import GroundTruth
    config = load_run_config(args.config)
    overrides = {k: v for k, v in (("nodes", args.nodes),) if v is not None}
    config = dataclasses.replace(config, seed=config.seed if args.seed is None else args.seed,
                                 babble=dataclasses.replace(config.babble, **overrides)).validate()
    out = Path(args.out)
    paths = _graph_paths(out)
    write_atomic(paths["config"], dump_config(config))
    progress = args.progress
    graph = babble(config, out, progress_callback=lambda done, total: progress("babbling", done, total))
    summary = graph.summary()
    write_json(paths["summary"], summary)
    written = [out, paths["summary"], paths["config"]]
    if not args.no_figures:
        figure_3a(graph, paths["fig3a"])
        figure_3b(graph, GroundTruth(config.world), paths["fig3b"])
        written += [paths["fig3a"], paths["fig3b"]]
    _wrote(*written)
    _print_result(args, side_by_side(summary), summary)
    return 0


def _graph_info(args) -> int:
    from pps_drake.agent.graph import PPSGraph
    summary = PPSGraph.load(args.file).summary()
    _print_result(args, side_by_side(summary), summary)
    return 0


def _trial_runner(config, graph, meshcat):
    """With a live Meshcat the trials run in this process, drawn as they run; else the default runners."""
    if meshcat is None:
        return None
    from pps_drake.experiments.runner import TrialRunner
    return lambda: TrialRunner(config, graph, meshcat=meshcat)


def _reach(args) -> int:
    with RunLock(args.out):
        return _reach_locked(args)


def _reach_locked(args) -> int:
    from pps_drake.agent.graph import PPSGraph
    from pps_drake.config import load_run_config
    from pps_drake.experiments.reach_experiments import ReachExperiments
    from pps_drake.experiments.sets import REACH_SETS
    from pps_drake.report.stages import reach_markdown, write_reach_outputs
    config = load_run_config(args.config)
    reach_settings = config.reach if args.trials is None else dataclasses.replace(config.reach, trials=args.trials)
    config = dataclasses.replace(config, seed=config.seed if args.seed is None else args.seed,
                                 reach=reach_settings).validate()
    graph = PPSGraph.load(args.graph)
    meshcat = _meshcat(args)
    workers = 1 if meshcat else args.workers
    results = ReachExperiments(config, graph, args.out, args.progress, workers,
                               make_runner=_trial_runner(config, graph, meshcat),
                               allow_world_mismatch=args.allow_world_mismatch).run()
    write_reach_outputs(results, args.out, config)
    _wrote(*(Path(args.out) / n for n in ("reach.json", "reach.md", "fig5.png", "fig7.png", "config.yaml")))
    _print_result(args, reach_markdown(results), {k: results[k] for k in ("exp4", "fig5", "depth_scale_px_per_m")}
                  | {"exp2": {k: v for k, v in results["exp2"].items() if k != "records"}}
                  | {name: results[name]["reliability"] for name in REACH_SETS})
    _hold_meshcat(meshcat)
    return 0


def load_results(folder: str | Path, name: str, command: str) -> dict:
    """A stage's results file (e.g. reach.json) from its folder, or one clear error."""
    from pps_drake.errors import PpsError
    path = Path(folder) / name
    if not path.is_file():
        raise PpsError(f"no {name} in {folder}: run `pps-drake {command}` there first")
    try:
        return json.loads(path.read_text())
    except ValueError as e:
        raise PpsError(f"{path} is not valid JSON ({e}); rerun `pps-drake {command}`") from None


def _grasp(args) -> int:
    with RunLock(args.out):
        return _grasp_locked(args)


def _grasp_locked(args) -> int:
    from pps_drake.agent.graph import PPSGraph
    from pps_drake.config import load_run_config
    from pps_drake.experiments.grasp_experiments import GraspExperiments
    from pps_drake.experiments.sets import GRASP_SETS
    from pps_drake.report.stages import grasp_markdown, write_grasp_outputs
    reach_results = load_results(args.reach, "reach.json", "reach")
    config_file = args.config or Path(args.reach) / "config.yaml"
    config = load_run_config(config_file)
    graph = PPSGraph.load(args.graph)
    meshcat = _meshcat(args)
    workers = 1 if meshcat else args.workers
    results = GraspExperiments(config, graph, reach_results, args.out, args.progress, workers,
                               make_runner=_trial_runner(config, graph, meshcat),
                               allow_world_mismatch=args.allow_world_mismatch).run()
    write_grasp_outputs(results, args.out, config)
    _wrote(*(Path(args.out) / n for n in ("grasp.json", "grasp.md", "fig9.png", "fig11.png", "fig12.png",
                                          "config.yaml")))
    summary = {name: {k: v for k, v in results[name].items() if k not in ("records", "examples")}
               for name in GRASP_SETS} | {k: results[k] for k in ("exp9", "exp10", "agreement")}
    _print_result(args, grasp_markdown(results), summary)
    _hold_meshcat(meshcat)
    return 0


def _reproduce(args) -> int:
    from pps_drake.pipeline import Pipeline, load_profile
    config = load_profile(args.profile, args.config, args.seed)
    results = Pipeline(config, args.out, args.progress, workers=args.workers).run(until=args.until)
    out = Path(args.out)
    _wrote(out / "report.md", out / "results.json", out / "stages.json", out / "config.yaml", "each stage's folder")
    _print_result(args, (out / "report.md").read_text(), results)
    return 0


def _sweep(args) -> int:
    from pps_drake.pipeline import load_profile
    from pps_drake.sweep import parse_seeds, sweep, sweep_markdown
    seeds = parse_seeds(args.seeds)
    summary = sweep(load_profile(args.profile, args.config), seeds, args.out, workers=args.workers,
                    scheduler=args.scheduler, until=args.until)
    _wrote(Path(args.out) / "sweep.json", Path(args.out) / "sweep.md", "seed-N/ for each seed")
    _print_result(args, sweep_markdown(summary, seeds), summary)
    return 0


def _identify(args) -> int:
    from pps_drake.experiments.identify_study import default_grid, load_grid, run_study
    from pps_drake.report.identify import markdown, write_outputs
    specs = load_grid(args.grid) if args.grid else default_grid()
    with RunLock(args.out):
        study = run_study(specs, args.out, workers=args.workers, progress=args.progress,
                          trajectories=args.trajectories)
        paths = write_outputs(study, args.out)
    _wrote(*paths, "setups/NAME/ for each set-up")
    _print_result(args, markdown(study), study)
    return 0


def _replay(args) -> int:
    from pps_drake.replay import replay
    meshcat = _meshcat(args)
    seen = replay(args.folder, args.trial, args.html, show_nodes=args.nodes, meshcat=meshcat,
                  allow_world_mismatch=args.allow_world_mismatch)
    _wrote(f"{args.html} (open it in a browser; it needs no network)")
    print(json.dumps(seen))
    _hold_meshcat(meshcat)
    return 0


def _analyze(args) -> int:
    from pps_drake.analysis.study import analyze, markdown
    results = analyze(args.graph, args.out, perception_nodes=args.perception_nodes, probe_nodes=args.probe_nodes)
    out = Path(args.out)
    _wrote(*(out / n for n in ("analysis.json", "analysis_nodes.npz", "analysis.md", "config.yaml")))
    _print_result(args, markdown(results), results)
    return 0


def _int_at_least(minimum: int, what: str):
    """An argparse type: an integer of at least `minimum`, or a one-line error naming `what` it must be."""
    def parse(text: str) -> int:
        value = int(text)
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{what}, not {text}")
        return value
    parse.__name__ = "integer"  # argparse's "invalid integer value: 'x'" for non-numbers
    return parse


_positive = _int_at_least(2, "must be an integer of at least 2")
_count = _int_at_least(1, "must be a positive integer")
_workers = _int_at_least(0, "workers must be 0 (one per available core) or more")
_seed = _int_at_least(0, "seed must be a non-negative integer")


def _add_workers(parser: argparse.ArgumentParser, what: str = "the trials") -> None:
    parser.add_argument("--workers", type=_workers, default=0,
                        help=f"processes for {what} (default 0: one per available core); the results do not "
                             "depend on it")


def _add_json(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the results as JSON instead of a table")


def _add_meshcat(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--meshcat", action="store_true",
                        help="draw the trials live in Meshcat (its URL goes to stderr); trials then run in this "
                             "process")


def _add_allow_world_mismatch(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--allow-world-mismatch", action="store_true",
                        help="use a graph babbled in another world (camera, scene, home or perception settings); "
                             "its stored percepts then do not fit this world, and the results record it")


def _add_config_choice(parser: argparse.ArgumentParser) -> None:
    from pps_drake.pipeline import PROFILES
    choice = parser.add_mutually_exclusive_group()
    choice.add_argument("--profile", choices=PROFILES, default=None,
                        help="quick (the default: minutes), paper (N = 3000, 40 placements) or handpicked (the "
                             "paper profile in the set-up chosen by hand before `pps-drake identify`)")
    choice.add_argument("--config", default=None, help="a RunConfig YAML file instead of a profile "
                                                       "(copy one from pps_drake/profiles/)")


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pps-drake", description="Learning and acting in peripersonal space "
                                     "(Juett and Kuipers), reimplemented on Drake and checked against its ground truth.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    talk = parser.add_mutually_exclusive_group()
    talk.add_argument("-v", "--verbose", action="store_true", help="say more on stderr (Drake's own messages too)")
    talk.add_argument("-q", "--quiet", action="store_true", help="only warnings and errors on stderr, no progress")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    scene = sub.add_parser("scene", help="render the home pose with three blocks and write the camera and joint facts",
                           description="Render the home pose with three seeded, unoccluded blocks and write rgb.png, "
                                       "depth.png (false colour), label.png, scene.json and config.yaml to --out.")
    scene.add_argument("--out", required=True, help="output folder (created if missing)")
    scene.add_argument("--config", default=None, help="a WorldConfig YAML file (defaults otherwise)")
    scene.add_argument("--seed", type=_seed, default=0, help="seed of the block placement (default 0)")
    _add_json(scene)
    scene.set_defaults(run=_scene)

    babble = sub.add_parser("babble", help="Experiment 1: build the PPS graph by motor babbling",
                            description="Build the PPS graph by motor babbling (paper section 3.2) and write it "
                                        "with a .summary.json, the .config.yaml used, and figures like Fig. 3. "
                                        "An interrupted run resumes from its checkpoint.")
    babble.add_argument("--nodes", type=_positive, default=None, help="number of nodes N (default: the config's)")
    babble.add_argument("--seed", type=_seed, default=None, help="seed (default: the config's)")
    babble.add_argument("--out", required=True, help="graph file to write, e.g. runs/graph.npz")
    babble.add_argument("--config", default=None, help="a RunConfig YAML file (defaults otherwise)")
    babble.add_argument("--no-figures", action="store_true", help="skip the Fig. 3 plots")
    _add_json(babble)
    babble.set_defaults(run=_babble)

    reach = sub.add_parser("reach", help="Experiments 2-7: learn a reliable reach on a saved graph",
                           description="Run Experiments 2-7 (paper section 4) in the dynamic world on a saved PPS "
                                       "graph: explore, learn the intersection property and distance, and evaluate "
                                       "the four reach policies on the same seeded placements. Writes reach.json, "
                                       "reach.md, fig5.png, fig7.png and config.yaml; resumes from its checkpoint.")
    reach.add_argument("--graph", required=True, help="a graph file written by `pps-drake babble`")
    reach.add_argument("--seed", type=_seed, default=None, help="seed of placements and choices (default: the config's)")
    reach.add_argument("--trials", type=_count, default=None, help="placements per evaluation (default: the config's)")
    reach.add_argument("--out", required=True, help="output folder")
    reach.add_argument("--config", default=None, help="a RunConfig YAML file (defaults otherwise)")
    _add_workers(reach)
    _add_meshcat(reach)
    _add_allow_world_mismatch(reach)
    _add_json(reach)
    reach.set_defaults(run=_reach)

    grasp = sub.add_parser("grasp", help="Experiments 8-12: learn a reliable grasp with the Palmar reflex",
                           description="Run Experiments 8-12 (paper section 5) in the dynamic world with the Palmar "
                                       "reflex on, on the reach results of the same graph and placements. Writes "
                                       "grasp.json, grasp.md, fig9.png, fig11.png, fig12.png and config.yaml; resumes "
                                       "from its checkpoint.")
    grasp.add_argument("--graph", required=True, help="the graph file the reach experiments used")
    grasp.add_argument("--reach", required=True, help="the output folder of `pps-drake reach`")
    grasp.add_argument("--out", required=True, help="output folder")
    grasp.add_argument("--config", default=None,
                       help="a RunConfig YAML file (default: the reach folder's config.yaml, so that seed and world match)")
    _add_workers(grasp)
    _add_meshcat(grasp)
    _add_allow_world_mismatch(grasp)
    _add_json(grasp)
    grasp.set_defaults(run=_grasp)

    analyze = sub.add_parser("analyze", help="check what the agent learned against Drake's ground truth",
                             description="Compare a saved graph's learned local Jacobians (eq. 12) with Drake's "
                                         "true image Jacobians, check its edges with the collision checker and "
                                         "its palm percepts against the label image. Writes analysis.json, "
                                         "analysis_nodes.npz (per-node true and learned Jacobians), analysis.md.")
    analyze.add_argument("--graph", required=True, help="a graph file written by `pps-drake babble`")
    analyze.add_argument("--out", required=True, help="output folder")
    analyze.add_argument("--perception-nodes", type=_count, default=200,
                         help="nodes whose palm percepts are re-rendered and checked (default 200)")
    analyze.add_argument("--probe-nodes", type=int, default=150,
                         help="nodes at which the small-move estimator is measured (default 150; 0: skip)")
    _add_json(analyze)
    analyze.set_defaults(run=_analyze)

    from pps_drake.pipeline import STAGES
    reproduce = sub.add_parser("reproduce", help="the whole paper: Experiments 1-12 and the analysis, resumable",
                               description="Run Experiment 1 through 12 and the ground-truth analysis as one "
                                           "pipeline into --out. A stage whose inputs are unchanged is skipped on a "
                                           "rerun; an interrupted one resumes. Writes report.md (every table beside "
                                           "the paper's) and results.json.")
    reproduce.add_argument("--out", required=True, help="output folder")
    _add_config_choice(reproduce)
    reproduce.add_argument("--seed", type=_seed, default=None, help="seed (default: the profile's or config's)")
    reproduce.add_argument("--until", choices=STAGES, default="analysis", help="stop after this stage")
    _add_workers(reproduce)
    _add_json(reproduce)
    reproduce.set_defaults(run=_reproduce)

    sweep = sub.add_parser("sweep", help="reproduce for several seeds in parallel; mean and 95 %% CI of every figure",
                           description="Run `reproduce` for each seed (each in DIR/seed-N, resumable) on local worker "
                                       "processes or a Dask cluster, and write sweep.json and sweep.md.")
    sweep.add_argument("--seeds", required=True, help="e.g. 0-9 or 0,2,5-7")
    sweep.add_argument("--out", required=True, help="output folder")
    _add_config_choice(sweep)
    _add_workers(sweep, "the seeds, one seed each")
    sweep.add_argument("--scheduler", default=None,
                       help="a Dask scheduler address (tcp://host:8786) instead of local workers; pip install '.[cluster]'")
    sweep.add_argument("--until", choices=STAGES, default="analysis", help="stop each seed after this stage")
    _add_json(sweep)
    sweep.set_defaults(run=_sweep)

    identify = sub.add_parser("identify", help="the paper's unreported set-up: held-in statistics of candidate set-ups",
                              description="Babble each candidate set-up (camera, table, blocks, depth range, node "
                                          "count) and measure the statistics the identification may use (Exps 1, 2, 4 "
                                          "and 5's held-in figures) without dynamics; write identify.json, "
                                          "identify.md and identify.png, each set-up's work in DIR/setups/ (a rerun "
                                          "resumes).")
    identify.add_argument("--out", required=True, help="output folder")
    identify.add_argument("--grid", default=None, help="a YAML file of set-ups (default: the built-in grid, "
                                                       "docs/experiments.md)")
    identify.add_argument("--trajectories", type=_count, default=102,
                          help="Exp 2 trajectories per set-up (default 102, the paper's)")
    _add_workers(identify, "the set-ups, one set-up each")
    _add_json(identify)
    identify.set_defaults(run=_identify)

    replay = sub.add_parser("replay", help="replay a saved trial in Meshcat and save it as a standalone HTML page",
                            description="Run a saved trial again (it is deterministic) with Drake's Meshcat "
                                        "recording, check its outcome, and save the recording as an HTML page that "
                                        "a browser opens offline.")
    replay.add_argument("folder", help="a `pps-drake reproduce` output folder")
    replay.add_argument("--trial", required=True, help="SET/INDEX, e.g. exp12/7, exp8_exp7/3, exp11/0 or exp7/2")
    replay.add_argument("--html", required=True, help="the HTML file to write")
    replay.add_argument("--nodes", action="store_true", help="draw the PPS graph's nodes (true palm points)")
    _add_meshcat(replay)
    _add_allow_world_mismatch(replay)
    replay.set_defaults(run=_replay)

    info = sub.add_parser("graph-info", help="print the Experiment 1 summary of a saved graph",
                          description="Print a saved PPS graph's Experiment 1 counts beside the paper's.")
    info.add_argument("file", help="a graph file written by `pps-drake babble`")
    _add_json(info)
    info.set_defaults(run=_graph_info)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    verbosity = -1 if args.quiet else 1 if args.verbose else 0
    setup_logging(verbosity)
    args.progress = Progress(enabled=verbosity >= 0)
    try:
        return args.run(args)
    except KeyboardInterrupt:
        args.progress.close()  # ends any bar's line first
        print("pps-drake: interrupted (rerun the same command to resume)", file=sys.stderr)
        return 130
    except Exception as e:  # one clear line; the traceback only on request
        if os.environ.get("PPS_DRAKE_DEBUG"):
            raise
        from pps_drake.errors import PpsError
        args.progress.close()
        if isinstance(e, OSError):  # the filesystem said no: the user can fix it
            where = f": {e.filename}" if e.filename else ""
            print(f"pps-drake: error: {e.strerror or type(e).__name__}{where}", file=sys.stderr)
            return 2
        message = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        prefix = "" if isinstance(e, PpsError) else f"{type(e).__name__}: "
        print(f"pps-drake: error: {prefix}{message}", file=sys.stderr)
        return 2 if isinstance(e, PpsError) else 1
    finally:
        args.progress.close()


if __name__ == "__main__":
    sys.exit(main())
