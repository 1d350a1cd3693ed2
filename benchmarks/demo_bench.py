"""demo benchmark: see tvsid/perf/demo.py (also part of `tvsid bench`)."""

from tvsid.perf.demo import main

if __name__ == "__main__":
    main()
