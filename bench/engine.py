"""Engine benchmark: see `ilcrc.bench` (also `ilcrc bench`). Usage: .venv/bin/python bench/engine.py --sizes 200 400"""

import sys

from ilcrc.bench import main

if __name__ == "__main__":
    sys.exit(main())
