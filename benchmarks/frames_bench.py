"""frames benchmark: see tvsid/perf/frames.py (also part of `tvsid bench`)."""

from tvsid.perf.frames import main

if __name__ == "__main__":
    main()
