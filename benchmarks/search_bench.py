"""search benchmark: see tvsid/perf/search.py (also part of `tvsid bench`)."""

from tvsid.perf.search import main

if __name__ == "__main__":
    main()
