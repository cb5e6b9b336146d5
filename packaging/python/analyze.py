"""The analysis command line (riderless.analysis.cli), from the repository root:

    .venv/bin/python packaging/python/analyze.py --dist dist --out dist/analysis
"""

import sys

from riderless.analysis.cli import main  # this file's folder is on sys.path: riderless is beside it

if __name__ == "__main__":
    sys.exit(main())
