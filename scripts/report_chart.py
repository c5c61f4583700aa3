#!/usr/bin/env python3
"""Copies one chart of a millpbm report (inline SVG, e.g. a study's report.html) into its own SVG file,
for docs pages: the chart whose title contains TITLE (the first one when several do).

Usage: scripts/report_chart.py REPORT.html TITLE OUT.svg"""
import re
import sys


def main(report: str, title: str, out: str) -> int:
    html = open(report, encoding="utf-8").read()
    for svg in re.findall(r"<svg .*?</svg>", html, re.S):
        first = re.search(r"<text[^>]*>(.*?)</text>", svg, re.S)
        if first and title in first.group(1):
            with open(out, "w", encoding="utf-8") as f:
                f.write('<?xml version="1.0" encoding="UTF-8"?>\n' + svg + "\n")
            return 0
    print(f"{report}: no chart titled '{title}'", file=sys.stderr)
    return 1


if __name__ == "__main__":
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(*sys.argv[1:]))
