import sys

from cpd_sweep.cli import main

sys.exit(main())
