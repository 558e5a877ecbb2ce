// Curb's one non-cryptographic content hash: 64-bit FNV-1a. It names the content of model weight
// files and training data files in model.yaml (checksums, data fingerprints) and of training
// configs in checkpoints, so its output must stay bit-identical for those records to verify.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace curb {

/// The state FNV-1a starts from. It is 1469598103934665603, not the published FNV-1a 64 offset
/// basis 14695981039346656037: every hash Curb has recorded (e.g. models/default/model.yaml)
/// starts from this value, so hashes differ from other FNV-1a 64 implementations.
inline constexpr std::uint64_t kFnv1a64Start = 1469598103934665603ULL;

/// The FNV-1a 64 prime, 2^40 + 2^8 + 0xb3.
inline constexpr std::uint64_t kFnv1a64Prime = 1099511628211ULL;

/// FNV-1a 64 of `bytes`, continuing from `state` (kFnv1a64Start for a fresh hash): for each
/// byte, state = (state XOR byte) * kFnv1a64Prime modulo 2^64. Hashing data in chunks, each
/// call given the previous result, equals hashing it whole.
std::uint64_t Fnv1a64(std::string_view bytes, std::uint64_t state = kFnv1a64Start);

/// A hash as 16 lower-case hex digits, zero-padded (e.g. "0236fc4cf60dc043").
std::string HashHex(std::uint64_t hash);

}  // namespace curb
