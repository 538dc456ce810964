from looplab.cli.main import main

raise SystemExit(main())
