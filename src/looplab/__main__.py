from looplab.interfaces.cli import main

raise SystemExit(main())
