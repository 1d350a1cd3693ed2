"""models benchmark: see tvsid/perf/models.py (also part of `tvsid bench`)."""

from tvsid.perf.models import main

if __name__ == "__main__":
    main()
