#!/usr/bin/env python3
"""Writes the README's suite tables from docs/suites/<name>.md (what scripts/suites.sh made).

Each table row links the suite's page and carries its suite version and its stamp (commit,
date, machine: the `- generated:` line scripts/suites.sh writes), so a number in the README
always says where it came from. The tables go between the README's markers
`<!-- suites:begin -->` / `<!-- suites:end -->` (per-chunk suites) and
`<!-- tracking-suites:begin -->` / `<!-- tracking-suites:end -->` (localization over time).

Usage: scripts/suite_tables.py [--check]   (--check: exit 1 when the README is stale)
"""

from __future__ import annotations

import argparse
import pathlib
import re
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
SUITES = REPO / "docs" / "suites"
CHUNK_SUITES = ["indoor", "unknown-scale", "single-view", "exterior", "real-drawings", "ambiguous"]
TRACKING_SUITES = ["tracking", "kidnap", "wrong-floorplan", "tours-ci"]


def header(text: str) -> tuple[str, str]:
    """The suite version and the stamp of a suite page."""
    version = re.search(r"^# Suite `[^`]+` \(version (\d+)\)", text, re.M)
    stamp = re.search(r"^- generated: (.+)$", text, re.M)
    return (version.group(1) if version else "?",
            stamp.group(1).strip() if stamp else "not stamped")


def rows(text: str, columns: int) -> dict[str, list[str]]:
    """The rows of every two-or-more-column table in `text`, keyed by their first cell."""
    out: dict[str, list[str]] = {}
    for line in text.splitlines():
        if not line.startswith("| ") or line.startswith("|---"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == columns:
            out.setdefault(cells[0], cells[1:])
    return out


def first_metric_table(text: str) -> dict[str, str]:
    """The `| metric | value |` table at the top of a suite page."""
    start = text.index("| metric | value |")
    block = text[start:].split("\n\n", 1)[0]
    return {k: v[0] for k, v in rows(block, 2).items()}


def chunk_table() -> str:
    out = ["| suite | version, stamp | scenes / views / chunks | coverage | combined (30 deg, 20 %) | "
           "Ang@5/10/20/30 | Pos@5/10/20 % | combined metric (30 deg, 1 m) | published-pose precision "
           "(published) | rejection rate | ms per chunk (median / p90) |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name in CHUNK_SUITES:
        path = SUITES / f"{name}.md"
        if not path.is_file():
            continue
        text = path.read_text()
        version, stamp = header(text)
        m = first_metric_table(text)
        precision_key = next(k for k in m if k.startswith("published-pose precision"))
        published = re.search(r"\((\d+) published\)", precision_key)
        out.append(" | ".join([
            f"| [`{name}`](docs/suites/{name}.md)", f"v{version}, {stamp}",
            m["scenes / views / chunks"], m["coverage"], m["combined (30 deg, 20 %)"],
            m["Ang@5 / 10 / 20 / 30 deg"], m["Pos@5 / 10 / 20 %"],
            m["combined metric (30 deg, 1 m)"],
            f"{m[precision_key]} ({published.group(1) if published else '?'})",
            m["rejection rate"], m["time per chunk, ms (median / p90)"]]) + " |")
    return "\n".join(out) + "\n"


def tracking_table() -> str:
    out = ["| suite | version, stamp | split | online recall (10 deg, 0.5 m) | after the first third | "
           "online precision (20 deg, 1 m) | scenes with a correct fix | wrong-fix episodes (scenes) | "
           "kidnap: back within 3 chunks | wrong floorplan: nothing published | "
           "belief: leader is the truth (after the first third) |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name in TRACKING_SUITES:
        path = SUITES / f"{name}.md"
        if not path.is_file():
            continue
        text = path.read_text()
        version, stamp = header(text)
        online = text[text.index("| metric | train | held-out | all |"):].split("\n\n", 1)[0]
        r = rows(online, 4)
        for i, split in enumerate(["train", "held-out"]):
            def get(key: str) -> str:
                return r[key][i] if key in r else "-"
            out.append(" | ".join([
                f"| [`{name}`](docs/suites/{name}.md)" if i == 0 else "|",
                f"v{version}, {stamp}" if i == 0 else "", split,
                get("online recall (10 deg, 0.5 m)"),
                get("late online recall (after the first third)"),
                get("online precision (20 deg, 1 m)"), get("scenes with a correct fix"),
                get("wrong-fix episodes (scenes with any)"),
                get("kidnap recovered within 3 chunks"),
                get("wrong floorplan: nothing published"),
                f'{get("belief: leader is the truth (share of chunks)")} '
                f'({get("belief: the same after the first third")})']) + " |")
    return "\n".join(out) + "\n"


def walls_table() -> str:
    """The summary table of the walls page (per split: min and mean F1), with its stamp."""
    path = SUITES / "walls.md"
    if not path.is_file():
        return "(docs/suites/walls.md not generated yet: scripts/suites.sh walls)\n"
    text = path.read_text()
    _, stamp = header(text)
    start = text.index("| split | drawings |")
    block = text[start:].split("\n\n", 1)[0].rstrip("\n")
    return f"[`walls`](docs/suites/walls.md), {stamp}:\n\n{block}\n"


def replace_block(readme: str, name: str, body: str) -> str:
    begin, end = f"<!-- {name}:begin -->\n", f"<!-- {name}:end -->"
    a = readme.index(begin) + len(begin)
    b = readme.index(end, a)
    return readme[:a] + body + readme[b:]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--check", action="store_true", help="fail when the README is stale")
    args = p.parse_args(argv)
    path = REPO / "README.md"
    readme = path.read_text()
    new = replace_block(readme, "suites", chunk_table())
    new = replace_block(new, "tracking-suites", tracking_table())
    new = replace_block(new, "walls-suite", walls_table())
    if args.check:
        if new != readme:
            print("README.md's suite tables are stale: run scripts/suite_tables.py", file=sys.stderr)
            return 1
        return 0
    path.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
