import sys

from formation_campaign.driver import main

sys.exit(main())
