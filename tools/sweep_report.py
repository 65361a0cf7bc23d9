"""The sweep tables of seed folders that have finished, without running anything (a sweep run in parts).

    python tools/sweep_report.py SEED_FOLDER [SEED_FOLDER ...] --out DIR

Each SEED_FOLDER is a finished `reproduce` folder (e.g. a sweep's DIR/seed-N, or a single run). Their
configs (config.yaml beside each results.json, read through today's schema, so a field added since with
its default reads as the same config) must agree apart from the seed. Writes DIR/sweep.json and
DIR/sweep.md as `pps-drake sweep` does, and DIR/config.yaml; the folders' own results are only read.
"""
import argparse
import dataclasses
import json
import sys
from pathlib import Path

from pps_drake.config import dump_config, load_run_config_text
from pps_drake.fileio import write_atomic
from pps_drake.sweep import write_summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args()
    results, configs, where = {}, {}, {}
    for folder in args.folders:
        if not (folder / "results.json").is_file():
            sys.exit(f"{folder}: no results.json (the run has not finished)")
        config = load_run_config_text((folder / "config.yaml").read_text())
        if config.seed in results:
            sys.exit(f"{folder}: seed {config.seed} is given twice")
        results[config.seed] = json.loads((folder / "results.json").read_text())
        configs[config.seed] = dump_config(dataclasses.replace(config, seed=0))
        where[config.seed] = str(folder)
    first = next(iter(configs.values()))
    differ = [seed for seed, text in configs.items() if text != first]
    if differ:
        sys.exit(f"the configs of seeds {differ} differ from seed {next(iter(configs))}'s (apart from the seed)")
    seeds = sorted(results)
    args.out.mkdir(parents=True, exist_ok=True)
    write_atomic(args.out / "config.yaml", first)
    write_summary(args.out, {s: results[s] for s in seeds}, folders={str(s): where[s] for s in seeds})
    print(f"wrote {args.out / 'sweep.md'} and {args.out / 'sweep.json'} ({len(seeds)} seeds)")


if __name__ == "__main__":
    main()
