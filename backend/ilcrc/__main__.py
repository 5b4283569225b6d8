"""`python -m ilcrc ...` is the `ilcrc` command."""

import sys

from .cli import main

sys.exit(main())
