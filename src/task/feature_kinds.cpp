// The registry of feature kinds: the list in feature_kinds.def, one line per kind.
#include "itasc/task/feature_kind.hpp"

namespace itasc {

#define ITASC_FEATURE_KIND(accessor) const FeatureKind& accessor();
#include "feature_kinds.def"
#undef ITASC_FEATURE_KIND

const std::vector<const FeatureKind*>& featureKinds() {
  static const std::vector<const FeatureKind*> kinds = {
#define ITASC_FEATURE_KIND(accessor) &accessor(),
#include "feature_kinds.def"
#undef ITASC_FEATURE_KIND
  };
  return kinds;
}

const FeatureKind* findFeatureKind(const std::string& name) {
  for (const FeatureKind* k : featureKinds())
    if (name == k->name()) return k;
  return nullptr;
}

std::string featureKindNames() {
  std::string s;
  for (const FeatureKind* k : featureKinds()) s += (s.empty() ? "" : ", ") + std::string(k->name());
  return s;
}

std::array<int, 3> FeatureKind::angularBlock(const VirtualKinematicChain& f) const {
  std::array<int, 3> rot{-1, -1, -1};
  int n = 0;
  for (int k = 0; k < f.chain.size(); ++k) {
    if (f.chain[k].type != MotionType::Revolute) continue;
    if (n == 3) return {-1, -1, -1};
    rot[static_cast<std::size_t>(n++)] = f.chain[k].coordinate;
  }
  if (n != 3 || rot[0] == rot[1] || rot[0] == rot[2] || rot[1] == rot[2]) return {-1, -1, -1};
  return rot;
}

}  // namespace itasc
