// custom: any six primitive motions written by the user. Task-file keys: coordinates (six
// names), submotions (six of 1, 2, 3; default 1 1 2 2 3 3), chain (the `frame:` syntax over the
// coordinate names, six motions, one per coordinate).
#include <set>

#include "itasc/task/feature_kind.hpp"

namespace itasc {

namespace {
class Custom final : public FeatureKind {
 public:
  const char* name() const override { return "custom"; }
  std::vector<const char*> keys() const override { return {"coordinates", "submotions", "chain"}; }
  VirtualKinematicChain read(std::string n, int o1, int o2, const FeatureReader& r) const override {
    VirtualKinematicChain v;
    v.name = std::move(n);
    v.kind = &customKind();
    v.o1 = o1;
    v.o2 = o2;
    const std::vector<std::string> names = r.names("coordinates", 0);
    if (names.size() != 6) r.fail("coordinates", "a custom feature lists exactly six coordinate names");
    std::set<std::string> unique;
    for (std::size_t i = 0; i < 6; ++i) {
      v.coordinate_names[i] = names[i];
      if (!unique.insert(names[i]).second) r.failAt("coordinates", i, "coordinate name given twice");
    }
    v.submotion = {1, 1, 2, 2, 3, 3};
    if (r.has("submotions")) {
      const std::vector<double> s = r.numbers("submotions", 6);
      for (std::size_t i = 0; i < 6; ++i) {
        if (s[i] != 1 && s[i] != 2 && s[i] != 3) r.failAt("submotions", i, "a submotion is 1, 2 or 3 (I, II, III)");
        v.submotion[i] = static_cast<int>(s[i]);
      }
    }
    v.chain = r.chain("chain", [&](const std::string& c) { return v.coordinateIndex(c); });
    int motions = 0;
    std::set<int> used;
    for (int k = 0; k < v.chain.size(); ++k)
      if (v.chain[k].type != MotionType::Fixed) {
        ++motions;
        used.insert(v.chain[k].coordinate);
      }
    if (motions != 6 || used.size() != 6)
      r.fail("chain", "a VKC needs six primitive motions, one per feature coordinate (found " + std::to_string(motions) + ")");
    return v;
  }
};
}  // namespace

const FeatureKind& customKind() {
  static const Custom kind;
  return kind;
}

}  // namespace itasc
