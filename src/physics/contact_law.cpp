#include "dem/physics/contact_law.hpp"

namespace dem::phys {

double strain_energy(const ContactLaw& law, const ContactHistory& h, double overlap) {
  if (!h.active) return 0.0;
  const double fn = law.kn * (overlap > 0.0 ? overlap : 0.0);
  const double fs2 = h.shear[0] * h.shear[0] + h.shear[1] * h.shear[1] + h.shear[2] * h.shear[2];
  return 0.5 * (fn * fn / law.kn + fs2 / law.ks);
}

}  // namespace dem::phys
