"""``python -m primpc_drake.cli ...`` = ``primpc ...``."""

from primpc_drake.cli.main import main

raise SystemExit(main())
