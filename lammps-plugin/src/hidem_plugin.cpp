/* ----------------------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   Entry point called by LAMMPS's `plugin load` (and by the automatic
   loading of every *plugin.so on LAMMPS_PLUGIN_PATH at start-up).
------------------------------------------------------------------------- */

#include "hidem_plugin_api.h"

#include "bond_hidem_beam.h"
#include "fix_buoyancy.h"
#include "fix_hidem_beam_store.h"
#include "lammps.h"

using namespace LAMMPS_NS;

static Bond *bond_hidem_beam_creator(LAMMPS *lmp)
{
  return new BondHidemBeam(lmp);
}

static Fix *fix_buoyancy_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixBuoyancy(lmp, narg, arg);
}

static Fix *fix_hidem_beam_store_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixHidemBeamStore(lmp, narg, arg);
}

extern "C" __attribute__((visibility("default"))) void lammpsplugin_init(void *lmpptr, void *handle,
                                                                         void *regfunc)
{
  auto lmp = static_cast<LAMMPS *>(lmpptr);
  auto reg = reinterpret_cast<hidem_regfunc>(regfunc);
  hidem_plugin_t plugin;

  // the plugin is written against the public Bond/Fix API only, so it takes
  // the version string of the LAMMPS that loads it (no version.h needed)
  plugin.version = lmp->version;
  plugin.author = "pyhidem developers";
  plugin.handle = handle;

  plugin.style = "bond";
  plugin.name = "hidem/beam";
  plugin.info = "breakable Euler-Bernoulli beam (HiDEM), co-rotational";
  plugin.creator.v1 = (hidem_factory1 *) &bond_hidem_beam_creator;
  (*reg)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "buoyancy";
  plugin.info = "exact spherical-cap buoyancy with water and air drag";
  plugin.creator.v2 = (hidem_factory2 *) &fix_buoyancy_creator;
  (*reg)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "HIDEM/BEAM/STORE";
  plugin.info = "internal: per-bond reference state of bond_style hidem/beam";
  plugin.creator.v2 = (hidem_factory2 *) &fix_hidem_beam_store_creator;
  (*reg)(&plugin, lmp);
}
