"""What both random differential tests share (`random_fll.py`, `random_fis.py`): the command
line and the call of `fuzzyc eval` on their points."""
import argparse
import csv
import io
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main(doc, run, n, what):
    """Parses `--seed --n --bin --keep` (`n` files by default, `what` they are) and calls
    `run(args, folder)` with the folder the files go to: `--keep`'s, or a temporary one."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1, help="first seed")
    ap.add_argument("--n", type=int, default=n, help=f"number of {what}")
    ap.add_argument("--bin", default=os.path.join(ROOT, "target/release/fuzzyc"))
    ap.add_argument("--keep", help=f"write the {what} into this folder")
    args = ap.parse_args()
    if not os.access(args.bin, os.X_OK):
        sys.exit(f"{args.bin}: no fuzzyc there (cargo build --release -p fuzzyc, or --bin)")
    if args.n < 1:
        sys.exit(f"--n {args.n}: at least 1")
    if args.keep:
        os.makedirs(args.keep, exist_ok=True)
        run(args, args.keep)
    else:
        with tempfile.TemporaryDirectory() as folder:
            run(args, folder)


def evaluate(cmd, header, points):
    """Runs `cmd` (a `fuzzyc eval … --input -`) on `points` as CSV under `header`; returns its
    output rows as dicts, or, where fuzzyc refuses, the first `error` line of its stderr."""
    stdin = header + "\n" + "\n".join(",".join(repr(x) for x in p) for p in points) + "\n"
    r = subprocess.run(cmd, input=stdin, capture_output=True, text=True)
    if r.returncode != 0:
        return next((l for l in r.stderr.splitlines() if l.startswith("error")), "")
    return list(csv.DictReader(io.StringIO(r.stdout)))
