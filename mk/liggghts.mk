# make liggghts: Debian's LIGGGHTS-PUBLIC 3.8 (`apt-get install liggghts`) when no
# `liggghts` is on PATH; a no-op when there is one. `make test` calls it unless
# PYHIDEM_ENGINES leaves out liggghts; tests/test_rubble.py then runs the rubble
# scene on it next to LAMMPS. About 1 min measured (apt, with its VTK/Qt libraries).
# Included from the Makefile.
.PHONY: liggghts

liggghts:
	@bash scripts/install_liggghts.sh || { \
	  echo "make: LIGGGHTS could not be installed; see the messages above." >&2; \
	  echo "      To test without it: make test PYHIDEM_ENGINES='wheel openmpi' (or PYHIDEM_ENGINES=wheel)." >&2; \
	  exit 1; }
