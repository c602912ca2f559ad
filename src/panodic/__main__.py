from panodic.cli.main import main

raise SystemExit(main())
