# make lammps-openmpi: LAMMPS 4Feb2025 (Debian trixie's source package) built
# against Debian's Open MPI, with the hidem plugin built for it, in
# .lammps-openmpi/ (bin/lmp, plugins/hidemplugin.so). `make test` builds it
# (unless PYHIDEM_ENGINES leaves out openmpi) and tests/test_openmpi.py runs
# against it. From scratch: 3.5 min measured on 2 cores (7.5 with the apt
# installs under load); afterwards a no-op until the plugin's sources change
# (then only the plugin is rebuilt, incrementally).
# Included from the Makefile.
.PHONY: lammps-openmpi lammps-openmpi-clean

LAMMPS_OPENMPI_JOBS ?= 2
LAMMPS_OPENMPI_STAMP := .lammps-openmpi/.pyhidem-built
LAMMPS_OPENMPI_DEPS := scripts/build_lammps_openmpi.sh scripts/common.sh $(shell find lammps-plugin -type f \( -name '*.cpp' -o -name '*.h' -o -name 'CMakeLists.txt' \) 2>/dev/null)

lammps-openmpi: $(LAMMPS_OPENMPI_STAMP)

$(LAMMPS_OPENMPI_STAMP): $(LAMMPS_OPENMPI_DEPS)
	@JOBS=$(LAMMPS_OPENMPI_JOBS) bash scripts/build_lammps_openmpi.sh || { \
	  echo "make: the Open MPI LAMMPS (.lammps-openmpi/) could not be built; see the messages above." >&2; \
	  echo "      To test without it: make test PYHIDEM_ENGINES='wheel liggghts' (or PYHIDEM_ENGINES=wheel)." >&2; \
	  exit 1; }
	@touch $@

lammps-openmpi-clean:
	rm -rf .lammps-openmpi/build .lammps-openmpi/plugin-build .lammps-openmpi/bin \
	       .lammps-openmpi/lib .lammps-openmpi/plugins $(LAMMPS_OPENMPI_STAMP)
