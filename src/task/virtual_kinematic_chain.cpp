#include "itasc/task/virtual_kinematic_chain.hpp"

#include "itasc/task/feature_kind.hpp"

namespace itasc {

const char* VirtualKinematicChain::typeName() const { return kind ? kind->name() : "?"; }

int VirtualKinematicChain::coordinateIndex(const std::string& n) const {
  for (int i = 0; i < 6; ++i)
    if (coordinate_names[static_cast<std::size_t>(i)] == n) return i;
  return -1;
}

std::array<int, 3> VirtualKinematicChain::angularBlock() const {
  return kind ? kind->angularBlock(*this) : std::array<int, 3>{-1, -1, -1};
}

}  // namespace itasc
