// The IAD scheme's arithmetic (-sph_scheme iad): pure functions of one particle or one pair, no
// traversal (src/physics/schemes/iad/iad_matrix.cpp and iad_force.cpp run them).
//
// Integral approach to derivatives (IAD; Garcia-Senz, Cabezon & Escartin 2012, A&A 538, A9,
// section 2; Rosswog 2015, MNRAS 448, 3628, section 2.1; the matrix-inversion gradients of
// MAGMA2, Rosswog 2020, MNRAS 498, 4230, section 2.2). Notation: x_ab = x_a - x_b (minimum
// image), V_b = m_b / rho_b, W_ab(h_a) the kernel of support radius h_a:
//   tau_a     = sum_b V_b x_ab (x) x_ab W_ab(h_a)                  (a d x d matrix)
//   C_a       = tau_a^-1                                            (Eigen, per particle)
//   grad f_a  = C_a sum_b V_b (f_b - f_a) (x_b - x_a) W_ab(h_a)     exact for every linear f on
//                                                                   any particle set with tau_a
//                                                                   invertible (tested); where
//                                                                   it is singular, C_a = d/tr I
//                                                                   (IsotropicInverse)
// The antisymmetric form (IAD_0 of Garcia-Senz et al. 2012, section 2.2; Rosswog 2015, eqs. for
// "IA" SPH) replaces grad_a W_ab(h_a) in the conservative equations by
//   G_a = -C_a x_ab W_ab(h_a),  G_b = -C_b x_ab W_ab(h_b)   (G_b of the pair (b, a) is -G_b here)
//   dv_a/dt = -sum_b m_b [P_a/rho_a^2 G_a + P_b/rho_b^2 G_b]
//   de_a/dt =  P_a/rho_a^2 sum_b m_b v_ab . G_a
//   drho_a/dt = sum_b m_b v_ab . G_a          (-sph_density continuity)
// Each pair's force is antisymmetric in (a, b) and the energy terms are the matching work, so
// linear momentum and total energy are conserved to round-off (tested); angular momentum is not
// exactly (G_a is not parallel to x_ab), and the momentum equation itself is not linearly exact
// (IAD_0 gives that up for conservation). No grad-h terms (Omega = 1): the IAD gradient does not
// come from a Lagrangian.
//
// Dissipation: the schemes' shared viscosity and conductivity
// (src/physics/schemes/dissipation_iact.hpp) with gradbar W replaced by (G_a + G_b) / 2 and
// r_hat . gradbar W by r_hat . (G_a + G_b) / 2. With -sph_av_reconstruct the viscosity's
// velocity jump is taken between the velocities linearly reconstructed to the pair's midpoint,
// with the van Leer (1974) slope limiter in the form of Frontiere, Raskin & Owen 2017 (J. Comput.
// Phys. 332, 160, section 2.3) and MAGMA2 (Rosswog 2020, section 2.4):
//   v_a^rec = v_a - Phi_ab/2 (grad v)_a x_ab,   v_b^rec = v_b + Phi_ab/2 (grad v)_b x_ab
//   Phi_ab  = max(0, min(1, 4 A_ab / (1 + A_ab)^2)),  A_ab = x_ab.(grad v)_a x_ab / x_ab.(grad v)_b x_ab
//   w_ab    = (v_a^rec - v_b^rec) . x_ab / r            (in v_sig and in Pi_ab)
// with (grad v)_a the IAD gradient above. For a linear velocity field both gradients are exact
// and equal, Phi = 1, and v_a^rec = v_b^rec: the viscosity vanishes (tested). At a shock the
// gradients on the two sides differ, Phi falls towards 0 and the viscosity acts on the full jump.
// Phi is symmetric in (a, b) (A -> 1/A leaves 4A/(1+A)^2 unchanged), so Pi_ab stays symmetric;
// the viscous heating uses the particles' own v_ab, which keeps the total energy exact. MAGMA2's
// extra reduction of Phi for very close pairs (its eta_crit factor) is not applied.
#pragma once

#include <petscsys.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstddef>

#include "physics/lane_sums.hpp"
#include "physics/schemes/classic/classic_iact.hpp"
#include "physics/schemes/dissipation_iact.hpp"

namespace sphark::iad {

// A d x d matrix stored as 3 x 3, row-major, zeros beyond d (9 values per particle).
inline constexpr int kMat = 9;

// Adds one neighbour's term V_b W x_ab (x) x_ab to tau (the term of the matrix tau_a).
template <int D>
inline void AddMatrixTerm(double v_w, const double *dx, double *tau) {
  for (int i = 0; i < D; ++i)
    for (int j = 0; j < D; ++j) tau[3 * i + j] += v_w * dx[i] * dx[j];
}

// Adds one neighbour's term of the gradient sum B = sum_b V_b W (f_a - f_b) (x) x_ab for a field of
// D components, whose gradient is then B C (IadGradient): (f_b - f_a) (x) (x_b - x_a) = (f_a -
// f_b) (x) x_ab.
template <int D>
inline void AddGradientTerm(double v_w, const double *df_ab, const double *dx, double *B) {
  for (int i = 0; i < D; ++i)
    for (int j = 0; j < D; ++j) B[3 * i + j] += v_w * df_ab[i] * dx[j];
}

// C = tau^-1 (Eigen's closed-form inverse for d <= 3). Returns false when tau is singular to
// working precision (the neighbours lie on a lower-dimensional set): reciprocal condition
// number below 1e-12 in the max norm, or a non-finite result.
template <int D>
inline bool InvertMatrix(const double *tau, double *C) {
  Eigen::Matrix<double, D, D> t;
  for (int i = 0; i < D; ++i)
    for (int j = 0; j < D; ++j) t(i, j) = tau[3 * i + j];
  if (!(t.determinant() != 0)) return false;
  const Eigen::Matrix<double, D, D> c = t.inverse();
  const double norm_t = t.cwiseAbs().rowwise().sum().maxCoeff();
  const double norm_c = c.cwiseAbs().rowwise().sum().maxCoeff();
  if (!std::isfinite(norm_c) || !(norm_t * norm_c < 1e12)) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C[3 * i + j] = (i < D && j < D) ? c(i, j) : 0.0;
  return true;
}

// The fallback where tau is singular: the inverse of tau's isotropic part, C = d / tr(tau) I
// (0 without neighbours), what C would be for an isotropic neighbourhood.
template <int D>
inline void IsotropicInverse(const double *tau, double *C) {
  double tr = 0;
  for (int i = 0; i < D; ++i) tr += tau[4 * i];
  for (int k = 0; k < kMat; ++k) C[k] = 0;
  if (tr > 0)
    for (int i = 0; i < D; ++i) C[4 * i] = D / tr;
}

// grad f = B C: (grad f)[i][j] = d f_i / d x_j, as 3 x 3.
template <int D>
inline void IadGradient(const double *B, const double *C, double *grad) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0;
      if (i < D && j < D)
        for (int k = 0; k < D; ++k) s += B[3 * i + k] * C[3 * k + j];
      grad[3 * i + j] = s;
    }
}

// The van Leer limiter Phi = max(0, min(1, 4A/(1+A)^2)) of A = num / den, as 4 num den / (num +
// den)^2 (the same for den != 0, symmetric in num and den, no division by den alone): 0 when
// num den <= 0 (opposite curvatures, or a zero gradient on one side). Never above 1 (AM-GM).
inline double VanLeerLimiter(double num, double den) {
  const double nd = num * den, s = num + den;
  return nd > 0 ? 4 * nd / (s * s) : 0.0;
}

// x . M x for a 3 x 3 matrix (zeros beyond D) and a separation x.
template <int D>
inline double Quadratic(const double *M, double dx0, double dx1, double dx2) {
  const double x[3] = {dx0, dx1, dx2};
  double s = 0;
  for (int i = 0; i < D; ++i)
    for (int j = 0; j < D; ++j) s += x[i] * M[3 * i + j] * x[j];
  return s;
}

// (M x)_i for a 3 x 3 matrix and a separation.
template <int D>
inline double Row(const double *M, int i, double dx0, double dx1, double dx2) {
  double s = M[3 * i] * dx0;
  if constexpr (D > 1) s += M[3 * i + 1] * dx1;
  if constexpr (D > 2) s += M[3 * i + 2] * dx2;
  return s;
}

// The per-particle arrays the pair terms read (all by particle index; y is the state): the
// classic scheme's fields (pfac = P / rho^2 here, no grad-h term; wscale = sigma / h^d, so
// W(r, h) = wscale f(q)), the IAD matrices C (kMat per particle) and, with reconstruction, the
// velocity gradients (kMat per particle).
struct Fields {
  classic::Fields base;
  const double *wscale, *C, *grad_v;
};

// Particle a's values, read once per particle.
struct Particle {
  classic::Particle base;
  double ws;
  const double *C, *grad_v;
};

template <int D>
inline Particle Load(const Fields &F, PetscInt a) {
  return Particle{classic::Load<D>(F.base, a), F.wscale[a], &F.C[(size_t)a * kMat],
                  F.grad_v ? &F.grad_v[(size_t)a * kMat] : nullptr};
}

// The terms of pair (a, b) at separation dx (minimum image), distance r, added to lane l. With
// or without conductivity and reconstruction, compile-time choices.
template <int D, bool Conduction, bool Reconstruct, class Profile, bool Switched = false>
inline void Pair(const Fields &F, const Particle &A, const Profile &profile, size_t b,
                 double dx0, double dx1, double dx2, double r, int l, classic::Sums &s) {
  const classic::Fields &B = F.base;
  const double *__restrict y = B.y;
  const int bs = B.bs, lv = B.lv;
  const double *vb = &y[b * bs + lv];
  const double dv0 = A.base.v0 - vb[0], dv1 = D > 1 ? A.base.v1 - vb[1] : 0.0,
               dv2 = D > 2 ? A.base.v2 - vb[2] : 0.0;
  const double vr = dv0 * dx0 + dv1 * dx1 + dv2 * dx2;  // v_ab . x_ab
  const double inv_r = 1.0 / r;
  double f_a, f_b, df;
  profile.Blend(r * A.base.ih, &f_a, &df);
  profile.Blend(r * B.inv_h[b], &f_b, &df);
  const double w_a = A.ws * f_a, w_b = F.wscale[b] * f_b;
  // G_a = -C_a x_ab W_ab(h_a), G_b = -C_b x_ab W_ab(h_b).
  const double *Cb = &F.C[b * kMat];
  const double ga0 = -w_a * Row<D>(A.C, 0, dx0, dx1, dx2), gb0 = -w_b * Row<D>(Cb, 0, dx0, dx1, dx2);
  const double ga1 = D > 1 ? -w_a * Row<D>(A.C, 1, dx0, dx1, dx2) : 0.0;
  const double gb1 = D > 1 ? -w_b * Row<D>(Cb, 1, dx0, dx1, dx2) : 0.0;
  const double ga2 = D > 2 ? -w_a * Row<D>(A.C, 2, dx0, dx1, dx2) : 0.0;
  const double gb2 = D > 2 ? -w_b * Row<D>(Cb, 2, dx0, dx1, dx2) : 0.0;
  const double m_b = B.mass[b];
  const double inv_rho_ab = 2.0 / (A.base.rho + B.rho[b]);
  // The velocity jump the viscosity sees: the particles' own, or the reconstructed one.
  double w_ab = vr * inv_r;
  if constexpr (Reconstruct) {
    const double *Gb = &F.grad_v[b * kMat];
    const double phi = VanLeerLimiter(Quadratic<D>(A.grad_v, dx0, dx1, dx2), Quadratic<D>(Gb, dx0, dx1, dx2));
    // v_a^rec - v_b^rec = v_ab - Phi/2 ((grad v)_a + (grad v)_b) x_ab, projected on x_ab.
    const double corr = Quadratic<D>(A.grad_v, dx0, dx1, dx2) + Quadratic<D>(Gb, dx0, dx1, dx2);
    w_ab = (vr - 0.5 * phi * corr) * inv_r;
  }
  const double v_sig_ab = iact::SignalVelocity(B.beta, A.base.c, B.cs[b], w_ab);
  const double pi = iact::ViscosityPi(B.alpha * 0.5 * (A.base.bal + B.bal[b]), v_sig_ab, w_ab, inv_rho_ab);
  // Pressure (IAD_0) and viscosity with (G_a + G_b) / 2.
  const double pa = A.base.pfac, pb = B.pfac[b];
  const double hp = 0.5 * pi;
  s.ax[l] -= m_b * (pa * ga0 + pb * gb0 + hp * (ga0 + gb0));
  s.ay[l] -= m_b * (pa * ga1 + pb * gb1 + hp * (ga1 + gb1));
  s.az[l] -= m_b * (pa * ga2 + pb * gb2 + hp * (ga2 + gb2));
  // Work of the pressure on a and of the viscosity (with the particles' own v_ab).
  const double vg_a = dv0 * ga0 + dv1 * ga1 + dv2 * ga2;
  const double vg_b = dv0 * gb0 + dv1 * gb1 + dv2 * gb2;
  double de = pa * m_b * vg_a + 0.25 * m_b * pi * (vg_a + vg_b);
  // Conductivity (Price 2008) with r_hat . (G_a + G_b) / 2.
  if constexpr (Conduction) {
    const double rg = 0.5 * ((ga0 + gb0) * dx0 + (ga1 + gb1) * dx1 + (ga2 + gb2) * dx2) * inv_r;
    de += m_b * rg *
          classic::ConductivityFlux(classic::PairAlphaU<Switched>(B, A.base, b), A.base.p, B.p[b], A.base.e,
                                    B.e[b], inv_rho_ab);
  }
  s.de[l] += de;
  s.dr[l] += m_b * vg_a;
  // The CFL's signal velocity from the particles' own v_ab, as Hydro::SignalVelocities computes it
  // at a state F was not evaluated at (the same limit either way).
  if constexpr (Reconstruct) s.vsig[l] = std::max(s.vsig[l], iact::SignalVelocity(B.beta, A.base.c, B.cs[b], vr * inv_r));
  else s.vsig[l] = std::max(s.vsig[l], v_sig_ab);
}

}  // namespace sphark::iad
