#include "zbar/kinematics/topology.hpp"

#include <algorithm>

namespace zbar {

std::optional<Joint> joint_from_name(std::string_view s) {
  for (int j = 0; j < kJointCount; ++j)
    if (kJointNames[j] == s) return static_cast<Joint>(j);
  return std::nullopt;
}

std::optional<Body> body_from_name(std::string_view s) {
  for (int b = 0; b < kBodyCount; ++b)
    if (kBodyNames[b] == s) return static_cast<Body>(b);
  return std::nullopt;
}

std::optional<Bore> bore_of(Body b, Joint j) {
  for (int i = 0; i < kBoreCount; ++i)
    if (kBoreInfo[i].body == b && kBoreInfo[i].joint == j) return static_cast<Bore>(i);
  return std::nullopt;
}

std::string bore_name(Bore b) {
  return std::string(name(body_of(b))) + ":" + std::string(name(joint_of(b)));
}

const std::array<BorePair, kBorePairCount>& bore_pairs() {
  static const std::array<BorePair, kBorePairCount> pairs = [] {
    std::array<BorePair, kBorePairCount> out{};
    int n = 0;
    for (int a = 0; a < kBoreCount; ++a)
      for (int b = a + 1; b < kBoreCount; ++b)
        if (kBoreInfo[a].body == kBoreInfo[b].body) out[n++] = {static_cast<Bore>(a), static_cast<Bore>(b)};
    return out;
  }();
  return pairs;
}

std::string bore_pair_name(const BorePair& p) {
  // Bores of one body are listed in joint order, so the labels are already alphabetical.
  return std::string(name(body_of(p.first))) + ":" + std::string(name(joint_of(p.first))) + "-" +
         std::string(name(joint_of(p.second)));
}

}  // namespace zbar
