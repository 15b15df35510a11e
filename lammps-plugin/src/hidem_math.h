/* -*- c++ -*- ----------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   Small inline vector and quaternion helpers for the plugin (the wheel ships
   no math_extra.h). Quaternions are (w, x, y, z), unit, and rotate body-frame
   vectors into the space frame, as LAMMPS's atom->quat does.
------------------------------------------------------------------------- */

#ifndef HIDEM_MATH_H
#define HIDEM_MATH_H

#include <cmath>

namespace HidemMath {

inline double dot3(const double *a, const double *b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

inline void cross3(const double *a, const double *b, double *c)
{
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

// c = a (x) b (Hamilton product)
inline void qmul(const double *a, const double *b, double *c)
{
  c[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  c[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  c[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  c[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

// c = conj(a) (x) b
inline void qconjmul(const double *a, const double *b, double *c)
{
  c[0] = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  c[1] = a[0] * b[1] - a[1] * b[0] - a[2] * b[3] + a[3] * b[2];
  c[2] = a[0] * b[2] + a[1] * b[3] - a[2] * b[0] - a[3] * b[1];
  c[3] = a[0] * b[3] - a[1] * b[2] + a[2] * b[1] - a[3] * b[0];
}

inline void qnormalize(double *q)
{
  const double n = 1.0 / std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  q[0] *= n;
  q[1] *= n;
  q[2] *= n;
  q[3] *= n;
}

// columns of the rotation matrix of unit quaternion q: c1 = R e1, c2 = R e2, c3 = R e3
inline void qcolumns(const double *q, double *c1, double *c2, double *c3)
{
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double xx = x * x, yy = y * y, zz = z * z;
  const double xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
  c1[0] = 1.0 - 2.0 * (yy + zz);
  c1[1] = 2.0 * (xy + wz);
  c1[2] = 2.0 * (xz - wy);
  c2[0] = 2.0 * (xy - wz);
  c2[1] = 1.0 - 2.0 * (xx + zz);
  c2[2] = 2.0 * (yz + wx);
  c3[0] = 2.0 * (xz + wy);
  c3[1] = 2.0 * (yz - wx);
  c3[2] = 1.0 - 2.0 * (xx + yy);
}

// unit quaternion of the rotation whose matrix has columns c1, c2, c3 (Shepperd's method)
inline void quat_from_columns(const double *c1, const double *c2, const double *c3, double *q)
{
  const double m00 = c1[0], m10 = c1[1], m20 = c1[2];
  const double m01 = c2[0], m11 = c2[1], m21 = c2[2];
  const double m02 = c3[0], m12 = c3[1], m22 = c3[2];
  const double tr = m00 + m11 + m22;
  if (tr > 0.0) {
    const double s = 2.0 * std::sqrt(1.0 + tr);
    q[0] = 0.25 * s;
    q[1] = (m21 - m12) / s;
    q[2] = (m02 - m20) / s;
    q[3] = (m10 - m01) / s;
  } else if (m00 > m11 && m00 > m22) {
    const double s = 2.0 * std::sqrt(1.0 + m00 - m11 - m22);
    q[0] = (m21 - m12) / s;
    q[1] = 0.25 * s;
    q[2] = (m01 + m10) / s;
    q[3] = (m02 + m20) / s;
  } else if (m11 > m22) {
    const double s = 2.0 * std::sqrt(1.0 + m11 - m00 - m22);
    q[0] = (m02 - m20) / s;
    q[1] = (m01 + m10) / s;
    q[2] = 0.25 * s;
    q[3] = (m12 + m21) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 + m22 - m00 - m11);
    q[0] = (m10 - m01) / s;
    q[1] = (m02 + m20) / s;
    q[2] = (m12 + m21) / s;
    q[3] = 0.25 * s;
  }
  qnormalize(q);
}

// rotation angle (0..pi) of unit quaternion q, accurate for small angles.
// Below 11.5 degrees (|sin(theta/2)| < 0.1) a series for 2 asin(s) is used
// (truncation < 3e-13 relative), which is exact enough and avoids atan2 in
// the hot loop: bonds break far below that angle.
inline double qangle(const double *q)
{
  const double s2 = q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  const double s = std::sqrt(s2);
  if (s2 < 0.01 && std::fabs(q[0]) > 0.99) {
    const double nrm2 = s2 + q[0] * q[0];    // 1 for a unit quaternion
    const double x2 = s2 / nrm2;
    const double x = s / std::sqrt(nrm2);
    // asin(x) = x (1 + x^2/6 + 3x^4/40 + 5x^6/112 + 35x^8/1152 + 63x^10/2816)
    const double p = 1.0 + x2 * (1.0 / 6.0 + x2 * (3.0 / 40.0 + x2 * (5.0 / 112.0 +
                     x2 * (35.0 / 1152.0 + x2 * (63.0 / 2816.0)))));
    return 2.0 * x * p;
  }
  return 2.0 * std::atan2(s, std::fabs(q[0]));
}

}    // namespace HidemMath

#endif
