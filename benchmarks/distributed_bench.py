"""distributed benchmark: see tvsid/perf/distributed.py (also part of `tvsid bench`)."""

from tvsid.perf.distributed import main

if __name__ == "__main__":
    main()
