import sys

from simgesture.cli.main import main

sys.exit(main())
