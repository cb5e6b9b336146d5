"""Compares two builds' archives entry by entry: tests/run.sh's reproducibility check.

    python tests/platforms/compare_builds.py FIRST_DIR SECOND_DIR

Every .fmu and .ssp of FIRST_DIR must be byte-identical to the one in SECOND_DIR; for each
that is not, the entries that differ (or are missing) are named. Exit 0 when all are identical.
"""

from __future__ import annotations

import hashlib
import sys
import zipfile
from pathlib import Path


def entries(path: Path) -> dict[str, tuple[str, tuple]]:
    with zipfile.ZipFile(path) as archive:
        return {i.filename: (hashlib.sha256(archive.read(i)).hexdigest(), i.date_time) for i in archive.infolist()}


def main(first: Path, second: Path) -> int:
    archives = sorted(p for p in first.iterdir() if p.suffix in (".fmu", ".ssp"))
    if not archives:
        print(f"no .fmu or .ssp in {first}")
        return 1
    failed = 0
    for a in archives:
        b = second / a.name
        if b.is_file() and a.read_bytes() == b.read_bytes():
            print(f"identical  {a.name}  {a.stat().st_size} bytes  sha256 {hashlib.sha256(a.read_bytes()).hexdigest()[:16]}")
            continue
        failed += 1
        if not b.is_file():
            print(f"DIFFERENT  {a.name}: missing in {second}")
            continue
        ea, eb = entries(a), entries(b)
        names = sorted(set(ea) | set(eb))
        changed = [n for n in names if ea.get(n) != eb.get(n)]
        print(f"DIFFERENT  {a.name}: entries {changed or '(same entries; the archive bytes differ)'}")
    print(f"{len(archives) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(Path(sys.argv[1]), Path(sys.argv[2])))
