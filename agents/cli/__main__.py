import sys

from smc_gym.agents.cli import main

sys.exit(main())
