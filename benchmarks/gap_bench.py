"""gap benchmark: see tvsid/perf/gap.py (also part of `tvsid bench`)."""

from tvsid.perf.gap import main

if __name__ == "__main__":
    main()
