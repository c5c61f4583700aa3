#!/usr/bin/env python3
"""Times two whole commands side by side: A and B run in turn (A B A B ...) so that a drift of the
machine's speed hits both alike, and the ratio A/B is taken pair by pair. Start-up and output
writing count, as they do for a user timing the command.

    python3 bench/compare_commands.py -n 20 --vs 'B COMMAND ...' -- A COMMAND ...

Prints, for A and B, the median (min, max) of wall and CPU seconds (user + system of the child,
from the kernel's accounting) and the median (min, max) of the pairwise ratios A/B. One warm-up
run of each is not counted. Exits non-zero if a command fails."""
import argparse
import resource
import shlex
import statistics
import subprocess
import sys
import time


def run_once(words):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(words, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"{shlex.join(words)}: exit {done.returncode}\n{done.stderr.decode(errors='replace')[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def spread(values):
    return f"{statistics.median(values):.4g} ({min(values):.4g} – {max(values):.4g})"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-n", type=int, default=10, help="pairs counted (default 10)")
    parser.add_argument("--vs", required=True, help="command B, one string split as a shell splits words")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="-- command A and its arguments")
    args = parser.parse_args()
    a = args.command[1:] if args.command[:1] == ["--"] else args.command
    b = shlex.split(args.vs)
    if not a:
        parser.error("no command A after --")
    run_once(a)
    run_once(b)
    wall_a, cpu_a, wall_b, cpu_b = [], [], [], []
    for _ in range(args.n):
        for words, wall, cpu in ((a, wall_a, cpu_a), (b, wall_b, cpu_b)):
            w, c = run_once(words)
            wall.append(w)
            cpu.append(c)
    print(f"A = {shlex.join(a)}\nB = {shlex.join(b)}\n{args.n} pairs, A and B in turn")
    print(f"A wall s {spread(wall_a)}   cpu s {spread(cpu_a)}")
    print(f"B wall s {spread(wall_b)}   cpu s {spread(cpu_b)}")
    print(f"A/B wall {spread([x / y for x, y in zip(wall_a, wall_b)])}")
    if min(cpu_b) > 0:
        print(f"A/B cpu  {spread([x / y for x, y in zip(cpu_a, cpu_b)])}")


if __name__ == "__main__":
    main()
