// Explicit momentum operators on the MAC grid; see momentum.hpp.
#include "grainflow/solver/fluid/momentum.hpp"

namespace grainflow::fluid {

void advection(const Grid& g, const Boundaries& bc, const FaceVector& u, FaceVector& adv) {
  for (int c = 0; c < 3; ++c) {
    const Array3& q = u.comp[static_cast<std::size_t>(c)];
    const double* Q = q.data();
    Array3& out = adv.comp[static_cast<std::size_t>(c)];
    for_unknown_faces(g, bc, c, [&](int i, int j, int k) {
      const std::size_t iq = q.index(i, j, k);
      double s = 0.0;
      const double qP = Q[iq];
      for (int e = 0; e < 3; ++e) {
        if (q.stride(e) == 0) continue;  // collapsed periodic direction: no variation
        const Array3& ue = u.comp[static_cast<std::size_t>(e)];
        const double* UE = ue.data();
        const std::ptrdiff_t se = q.stride(e);
        double Up, Um;
        if (e == c) {
          Up = 0.5 * (qP + Q[iq + se]);
          Um = 0.5 * (Q[iq - se] + qP);
        } else {
          const std::size_t ie = ue.index(i, j, k);
          const std::ptrdiff_t te = ue.stride(e), tc = ue.stride(c);
          Up = 0.5 * (UE[ie + te - tc] + UE[ie + te]);
          Um = 0.5 * (UE[ie - tc] + UE[ie]);
        }
        const double qm2 = Q[iq - 2 * se], qm1 = Q[iq - se], qp1 = Q[iq + se], qp2 = Q[iq + 2 * se];
        const double qfp = Up >= 0 ? tvd_face(qm1, qP, qp1) : tvd_face(qp2, qp1, qP);
        const double qfm = Um >= 0 ? tvd_face(qm2, qm1, qP) : tvd_face(qp1, qP, qm1);
        s += (Up * (qfp - qP) - Um * (qfm - qP)) / g.h[static_cast<std::size_t>(e)];
      }
      out(i, j, k) = s;
    });
  }
}

void viscous(const Grid& g, const Boundaries& bc, const FaceVector& u, const Array3& am, FaceVector& visc,
             FaceVector& diag) {
  const double* AM = am.data();
  for (int c = 0; c < 3; ++c) {
    const Array3& q = u.comp[static_cast<std::size_t>(c)];
    const double* Q = q.data();
    Array3& out = visc.comp[static_cast<std::size_t>(c)];
    Array3& dg = diag.comp[static_cast<std::size_t>(c)];
    const double hc = g.h[static_cast<std::size_t>(c)];
    const std::ptrdiff_t qc = q.stride(c), ac = am.stride(c);
    for_unknown_faces(g, bc, c, [&](int i, int j, int k) {
      const std::size_t iq = q.index(i, j, k), ia = am.index(i, j, k);
      double s = 0.0, a = 0.0;
      // Normal stress 2 μ ∂u_c/∂x_c at the cell centres on either side of the face.
      {
        const double mp = 2.0 * AM[ia], mm = 2.0 * AM[ia - ac];
        s += (mp * (Q[iq + qc] - Q[iq]) - mm * (Q[iq] - Q[iq - qc])) / (hc * hc);
        a += (mp + mm) / (hc * hc);
      }
      for (int e = 0; e < 3; ++e) {
        if (e == c || q.stride(e) == 0) continue;
        const double he = g.h[static_cast<std::size_t>(e)];
        const Array3& ue = u.comp[static_cast<std::size_t>(e)];
        const double* UE = ue.data();
        const std::size_t ie = ue.index(i, j, k);
        const std::ptrdiff_t qe = q.stride(e), ae = am.stride(e), te = ue.stride(e), tc = ue.stride(c);
        // Edges at +e and −e of the face: α_f μ averaged over the four cells around each.
        const double mp = 0.25 * (AM[ia - ac] + AM[ia] + AM[ia - ac + ae] + AM[ia + ae]);
        const double mm = 0.25 * (AM[ia - ac - ae] + AM[ia - ae] + AM[ia - ac] + AM[ia]);
        const double tp = (Q[iq + qe] - Q[iq]) / he + (UE[ie + te] - UE[ie + te - tc]) / hc;
        const double tm = (Q[iq] - Q[iq - qe]) / he + (UE[ie] - UE[ie - tc]) / hc;
        s += (mp * tp - mm * tm) / he;
        a += (mp + mm) / (he * he);
      }
      out(i, j, k) = s;
      dg(i, j, k) = a;
    });
  }
}

}  // namespace grainflow::fluid
