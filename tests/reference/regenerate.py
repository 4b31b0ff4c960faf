#!/usr/bin/env python3
"""Regenerates `expected.json`: the tutorial reference script's own output for every case below.

    python3 tests/reference/regenerate.py [path/to/tutorial_reference.py]

(default: ../shared/reference/tutorial_reference.py beside the repository, or $RRTRACE_REFERENCE).
Run from anywhere; paths in the cases are relative to the repository root. The integration test
`reference` compares rrtrace's `--rng python` runs against `expected.json` (no Python needed) and,
where the script is present, checks the script still produces exactly this file's contents.
"""
import json, os, subprocess, sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def cases():
    """(name, reference-script arguments). rrtrace runs the same flags with `plan --rng python`."""
    maps = [("tutorial_copy", "0.5", "0.05"), ("wide", "0.7", "0.1"), ("offset", "0.25", "0.2"), ("empty", "0.3", "0.0")]
    for name, step, bias in maps:
        for seed in ["0", "1", "17", "123456789012"]:
            yield (f"rrt-{name}-seed{seed}",
                   ["rrt", f"tests/reference/maps/{name}.toml", "--seed", seed, "--step", step, "--goal-bias", bias])
    for tries, seed in [("50", "3"), ("1000", "42")]:
        yield (f"shortcut-tries{tries}-seed{seed}",
               ["rrt", "maps/tutorial.toml", "--seed", "5", "--shortcut", tries, "--shortcut-seed", seed])
    for seed in ["0", "3"]:
        yield (f"rrt-star-tutorial-seed{seed}", ["rrt-star", "maps/tutorial.toml", "--seed", seed, "--max-iter", "800"])


def main():
    script = (sys.argv[1] if len(sys.argv) > 1 else os.environ.get("RRTRACE_REFERENCE")
              or os.path.join(ROOT, "..", "shared", "reference", "tutorial_reference.py"))
    out = []
    for name, args in cases():
        res = subprocess.run([sys.executable, script, *args], cwd=ROOT, check=True, capture_output=True, text=True)
        out.append({"name": name, "reference_args": args, "expected": json.loads(res.stdout)})
    with open(os.path.join(ROOT, "tests", "reference", "expected.json"), "w") as f:
        json.dump({"generated_by": "tests/reference/regenerate.py", "cases": out}, f, indent=1)
        f.write("\n")
    print(f"wrote {len(out)} cases to tests/reference/expected.json")


if __name__ == "__main__":
    main()
