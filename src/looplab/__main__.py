from looplab.cli.main import main

# guarded: a spawned worker process (core/parallel.py) imports the main module again as
# "__mp_main__", and must not run the command line a second time
if __name__ == "__main__":
    raise SystemExit(main())
