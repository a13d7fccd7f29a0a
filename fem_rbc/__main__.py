import sys

from fem_rbc.cli import main

sys.exit(main())
