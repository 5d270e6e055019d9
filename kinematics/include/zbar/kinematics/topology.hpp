#pragma once
// The fixed Z-bar topology of the reference study: nine joints A..I, five bodies,
// fourteen pin bores (one per body per joint it carries).
//
// Units: mm. Frame: front-frame system at the reference pose, x forward, y up.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace zbar {

enum class Joint : std::uint8_t { A, B, C, D, E, F, G, H, I };
inline constexpr int kJointCount = 9;

// Frame is the front frame (ground); the other four move.
enum class Body : std::uint8_t { Frame, Boom, BellCrank, BucketLink, Bucket };
inline constexpr int kBodyCount = 5;

// A bore is one body's hole for one joint. In the per-bore tolerance model every bore
// deviates on its own; two bores of one joint coincide once the pin is in (zero clearance).
enum class Bore : std::uint8_t {
  FrameA, FrameB, FrameC,
  BoomA, BoomD, BoomE, BoomF,
  BellCrankE, BellCrankG, BellCrankH,
  BucketLinkG, BucketLinkI,
  BucketF, BucketI,
};
inline constexpr int kBoreCount = 14;
// Bore coordinates as one parameter vector: bore b has x at 2b and y at 2b+1.
inline constexpr int kBoreParameterCount = 2 * kBoreCount;

struct BoreInfo {
  Body body;
  Joint joint;
};

inline constexpr std::array<BoreInfo, kBoreCount> kBoreInfo{{
    {Body::Frame, Joint::A}, {Body::Frame, Joint::B}, {Body::Frame, Joint::C},
    {Body::Boom, Joint::A}, {Body::Boom, Joint::D}, {Body::Boom, Joint::E}, {Body::Boom, Joint::F},
    {Body::BellCrank, Joint::E}, {Body::BellCrank, Joint::G}, {Body::BellCrank, Joint::H},
    {Body::BucketLink, Joint::G}, {Body::BucketLink, Joint::I},
    {Body::Bucket, Joint::F}, {Body::Bucket, Joint::I},
}};

constexpr int index(Joint j) { return static_cast<int>(j); }
constexpr int index(Body b) { return static_cast<int>(b); }
constexpr int index(Bore b) { return static_cast<int>(b); }

constexpr Body body_of(Bore b) { return kBoreInfo[index(b)].body; }
constexpr Joint joint_of(Bore b) { return kBoreInfo[index(b)].joint; }

constexpr std::array<std::string_view, kJointCount> kJointNames{"A", "B", "C", "D", "E", "F", "G", "H", "I"};
// Names as used in machine files ([bodies.<name>], [bores.<name>]) and in output keys.
constexpr std::array<std::string_view, kBodyCount> kBodyNames{"frame", "boom", "bell_crank", "bucket_link",
                                                              "bucket"};

constexpr std::string_view name(Joint j) { return kJointNames[index(j)]; }
constexpr std::string_view name(Body b) { return kBodyNames[index(b)]; }

std::optional<Joint> joint_from_name(std::string_view s);
std::optional<Body> body_from_name(std::string_view s);
// The bore of body b at joint j, if b carries j.
std::optional<Bore> bore_of(Body b, Joint j);
// "boom:F", the name of a bore in reports and messages.
std::string bore_name(Bore b);

// The intra-body bore distances: every pair of bores on one body (14 pairs), keyed
// "<body>:<J1>-<J2>" with the labels in alphabetical order, e.g. "boom:A-F".
struct BorePair {
  Bore first;
  Bore second;
};
inline constexpr int kBorePairCount = 14;
const std::array<BorePair, kBorePairCount>& bore_pairs();
std::string bore_pair_name(const BorePair& p);

}  // namespace zbar
