/* -*- c++ -*- ----------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   The C structure LAMMPS's plugin loader expects (LAMMPS src/lammpsplugin.h,
   stable since 2021). The PyPI wheel ships no lammpsplugin.h, so the plugin
   declares the same layout here; it is a plain C ABI and the same for every
   LAMMPS version since the PLUGIN package appeared.
------------------------------------------------------------------------- */

#ifndef HIDEM_PLUGIN_API_H
#define HIDEM_PLUGIN_API_H

extern "C" {
typedef void *(hidem_factory1) (void *);
typedef void *(hidem_factory2) (void *, int, char **);

struct hidem_plugin_t {
  const char *version;    // LAMMPS version the plugin was made for
  const char *style;      // "bond", "fix", ...
  const char *name;       // style name
  const char *info;
  const char *author;
  union {
    hidem_factory1 *v1;    // pair, bond, ... : creator(lmp)
    hidem_factory2 *v2;    // fix, compute, command : creator(lmp, narg, arg)
  } creator;
  void *handle;    // dlopen() handle passed in by LAMMPS
};

typedef void (*hidem_regfunc)(hidem_plugin_t *, void *);

__attribute__((visibility("default"))) void lammpsplugin_init(void *lmp, void *handle,
                                                              void *regfunc);
}

#endif
