"""paramid benchmark: see tvsid/perf/paramid.py (also part of `tvsid bench`)."""

from tvsid.perf.paramid import main

if __name__ == "__main__":
    main()
