import sys

from rovsim.cli import main

sys.exit(main())
