/* -*- c++ -*- ----------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   fix buoyancy: exact spherical-cap buoyancy of finite-size particles at a
   horizontal water level (constant or an equal-style variable), with
   optional linear and quadratic water and air drag (translational and
   rotational) relative to a uniform current / wind. Each particle stands for
   the volume m/rho_i; its buoyant force is rho_w*g*(m/rho_i) times the
   submerged volume fraction of a sphere of its radius. The force has a
   potential (fix_modify energy yes). See doc/fix_buoyancy.rst.
------------------------------------------------------------------------- */

#ifndef LMP_FIX_BUOYANCY_H
#define LMP_FIX_BUOYANCY_H

#include "fix.h"

#include <string>

namespace LAMMPS_NS {

class FixBuoyancy : public Fix {
 public:
  FixBuoyancy(class LAMMPS *, int, char **);
  ~FixBuoyancy() override;

  int setmask() override;
  void init() override;
  void setup(int) override;
  void min_setup(int) override;
  void post_force(int) override;
  void min_post_force(int) override;
  double compute_scalar() override;
  double compute_vector(int) override;

  // submerged volume fraction of a sphere and its potential, in terms of the
  // immersion s = depth of the lowest point below the water / (2R), clamped
  // to [0,1]: fraction = s^2 (3 - 2 s); the integral of the fraction over
  // the depth, divided by 2R, is s^3 - s^4/2.
  static double fraction(double s) { return s * s * (3.0 - 2.0 * s); }
  static double fraction_integral(double s) { return s * s * s * (1.0 - 0.5 * s); }

  enum { NVECTOR = 7 };

 protected:
  double rho_w, rho_i, zlevel, grav;
  std::string levelstr;    // equal-style variable name for the water level, "" = constant
  int levelvar;

  double c_lin, c_quad;           // water drag: linear (Pa s/m), quadratic (C_d)
  double cur[2];                  // water current (vx, vy)
  double a_lin, a_quad, rho_a;    // air drag: linear (Pa s/m), quadratic (C_d), air density
  double wind[2];                 // wind (vx, vy)
  double rotfac;                  // scale of the rotational drag torque (0 = none)
  int drag_water, drag_air;

  double acc[1 + NVECTOR];    // [0] energy, [1..] vector entries, this proc
  double acc_all[1 + NVECTOR];
  int reduced;

  void apply(int with_drag);
  void reduce();
};

}    // namespace LAMMPS_NS

#endif
