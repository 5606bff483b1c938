#include "snowtire/contact/point_set.hpp"

#include <stdexcept>

namespace snowtire::contact {

std::shared_ptr<PointSet> points_of(const std::shared_ptr<solver::Body>& b) {
  if (auto s = std::dynamic_pointer_cast<sph::SPHBody>(b)) return std::make_shared<SPHPoints>(s);
  if (auto f = std::dynamic_pointer_cast<fem::FEBody>(b)) return std::make_shared<NodePoints<fem::FEBody>>(f, "fem");
  if (auto r = std::dynamic_pointer_cast<fem::RigidSurface>(b)) return std::make_shared<NodePoints<fem::RigidSurface>>(r, "rigid");
  throw std::invalid_argument("contact: body '" + (b ? b->name() : std::string("null")) +
                              "' is not an SPH body, FE body or rigid surface");
}

}  // namespace snowtire::contact
