"""``python -m armpa_opt.bench perf [--quick] [--out FILE]``."""

from __future__ import annotations

import sys

from armpa_opt.bench.perf import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
