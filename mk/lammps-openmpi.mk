# make lammps-openmpi: LAMMPS 4Feb2025 (Debian trixie's source package) built
# against Debian's Open MPI, with the hidem plugin built for it, in
# .lammps-openmpi/ (bin/lmp, plugins/hidemplugin.so). Not part of `make test`;
# tests/test_openmpi.py runs against it when it is there. From scratch: 3.5 min measured on 2 cores (7.5 with the apt installs under load).
# Included from the Makefile by `-include mk/lammps-openmpi.mk`.
.PHONY: lammps-openmpi lammps-openmpi-clean

LAMMPS_OPENMPI_JOBS ?= 2

lammps-openmpi:
	JOBS=$(LAMMPS_OPENMPI_JOBS) bash scripts/build_lammps_openmpi.sh

lammps-openmpi-clean:
	rm -rf .lammps-openmpi/build .lammps-openmpi/plugin-build .lammps-openmpi/bin \
	       .lammps-openmpi/lib .lammps-openmpi/plugins
