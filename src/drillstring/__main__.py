import sys

from drillstring.cli import main

sys.exit(main())
