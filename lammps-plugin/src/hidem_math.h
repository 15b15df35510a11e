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

// the frame (columns a, b, c of the rotation matrix) of the product q r of
// unit quaternions q = (qw, qx, qy, qz) and r: the reference frame r of a
// beam end turned into space by its particle's orientation q. Scalar in and
// out, so that it inlines into the bond kernel's vectorised loop
inline void qtriad(double qw, double qx, double qy, double qz, double rw, double rx, double ry,
                   double rz, double &ax, double &ay, double &az, double &bx, double &by,
                   double &bz, double &cx, double &cy, double &cz)
{
  const double w = qw * rw - qx * rx - qy * ry - qz * rz;
  const double x = qw * rx + qx * rw + qy * rz - qz * ry;
  const double y = qw * ry - qx * rz + qy * rw + qz * rx;
  const double z = qw * rz + qx * ry - qy * rx + qz * rw;
  const double x2 = x + x, y2 = y + y, z2 = z + z;
  const double xx = x * x2, yy = y * y2, zz = z * z2;
  const double xy = x * y2, xz = x * z2, yz = y * z2, wx = w * x2, wy = w * y2, wz = w * z2;
  ax = 1.0 - (yy + zz);
  ay = xy + wz;
  az = xz - wy;
  bx = xy - wz;
  by = 1.0 - (xx + zz);
  bz = yz + wx;
  cx = xz + wy;
  cy = yz - wx;
  cz = 1.0 - (xx + yy);
}

// q a conjugate: the inverse rotation
inline void qconj(const double *q, double *out)
{
  out[0] = q[0];
  out[1] = -q[1];
  out[2] = -q[2];
  out[3] = -q[3];
}

// Hamilton product out = a b (out may not alias a or b)
inline void qmul(const double *a, const double *b, double *out)
{
  out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

// unit quaternion of the rotation whose matrix has columns c1, c2, c3 (an
// orthonormal right-handed frame): the inverse of qcolumns, to rounding
// (Shepperd's choice of the largest of w, x, y, z to divide by)
inline void qfromcolumns(const double *c1, const double *c2, const double *c3, double *q)
{
  // M[r][k] = column k, row r
  const double m00 = c1[0], m11 = c2[1], m22 = c3[2];
  const double trace = m00 + m11 + m22;
  if (trace > 0.0) {
    const double s = 2.0 * std::sqrt(1.0 + trace);
    q[0] = 0.25 * s;
    q[1] = (c2[2] - c3[1]) / s;
    q[2] = (c3[0] - c1[2]) / s;
    q[3] = (c1[1] - c2[0]) / s;
  } else if (m00 > m11 && m00 > m22) {
    const double s = 2.0 * std::sqrt(1.0 + m00 - m11 - m22);
    q[0] = (c2[2] - c3[1]) / s;
    q[1] = 0.25 * s;
    q[2] = (c2[0] + c1[1]) / s;
    q[3] = (c3[0] + c1[2]) / s;
  } else if (m11 > m22) {
    const double s = 2.0 * std::sqrt(1.0 + m11 - m00 - m22);
    q[0] = (c3[0] - c1[2]) / s;
    q[1] = (c2[0] + c1[1]) / s;
    q[2] = 0.25 * s;
    q[3] = (c3[1] + c2[2]) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 + m22 - m00 - m11);
    q[0] = (c1[1] - c2[0]) / s;
    q[1] = (c3[0] + c1[2]) / s;
    q[2] = (c3[1] + c2[2]) / s;
    q[3] = 0.25 * s;
  }
  qnormalize(q);
}

}    // namespace HidemMath

#endif
